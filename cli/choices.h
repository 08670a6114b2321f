// The CLI's value lists and their help texts, built from the library's
// registries (filters/filter.h kernelInfos, models/model.h modelInfos,
// io/volume_formats.h volumeFormats), so a new filter, model or format shows
// up in every option that takes one.
#pragma once

#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace vs_cli {

/// The names, in registry order, for CLI::IsMember.
std::vector<std::string> kernelNames();
std::vector<std::string> modelNames();
std::vector<std::string> dtypeNames();

/// "bartlett, box or gaussian".
std::string kernelList();
/// "bartlett (h(r) ∝ 1 - r/R, ...), box (...) or gaussian (...)": each name with its help.
std::string kernelChoices();
/// "paper (...), distance (...), exact (...) or point (...)".
std::string modelChoices();

/// Which volume files an option takes.
enum class VolumeFiles {
  Readable,   // info, slice, --like
  Writable,   // -o
  PerObject,  // --labels, --fractions: writable and not density-only
};
/// ".nrrd, .nii, .nii.gz, .vdb".
std::string extensionList(VolumeFiles which);
/// "NRRD, NIfTI-1 or OpenVDB".
std::string formatNames(VolumeFiles which);
/// ".nrrd (NRRD), .nii, .nii.gz (NIfTI-1) or .vdb (OpenVDB, written sparse: ...)":
/// extensions with the format's name, and whether it is written as a stream.
std::string formatChoices(VolumeFiles which);

/// `--compression fast|default|best|1-9` into `value` (empty: not given), its
/// help naming the formats that declare the "compression" option.
void addCompressionOption(CLI::App& command, std::string& value);

}  // namespace vs_cli
