#include "choices.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>

#include "volsample/core/strings.h"
#include "volsample/core/volume.h"
#include "volsample/filters/filter.h"
#include "volsample/io/volume_formats.h"
#include "volsample/models/model.h"

namespace vs_cli {

namespace {

bool takes(const vs::VolumeFormat& f, VolumeFiles which) {
  switch (which) {
    case VolumeFiles::Readable:
      return bool(f.read);
    case VolumeFiles::Writable:
      return bool(f.write);
    case VolumeFiles::PerObject:
      return bool(f.write) && !f.densityOnly;
  }
  return false;
}

}  // namespace

std::vector<std::string> kernelNames() { return vs::namesOf(vs::kernelInfos()); }
std::vector<std::string> modelNames() { return vs::namesOf(vs::modelInfos()); }

std::vector<std::string> dtypeNames() {
  std::vector<std::string> out;
  for (vs::DType t : {vs::DType::UInt8, vs::DType::UInt16, vs::DType::Float32})
    out.emplace_back(vs::dtypeName(t));
  return out;
}

std::string kernelList() { return vs::joinOr(kernelNames()); }
std::string kernelChoices() { return vs::choicesOf(vs::kernelInfos()); }
std::string modelChoices() { return vs::choicesOf(vs::modelInfos()); }

std::string extensionList(VolumeFiles which) {
  std::vector<std::string> all;
  for (const vs::VolumeFormat& f : vs::volumeFormats())
    if (takes(f, which)) all.insert(all.end(), f.extensions.begin(), f.extensions.end());
  return vs::joinOr(all, ", ");
}

std::string formatNames(VolumeFiles which) {
  std::vector<std::string> names;
  for (const vs::VolumeFormat& f : vs::volumeFormats())
    if (takes(f, which)) names.push_back(f.name);
  return vs::joinOr(names);
}

std::string formatChoices(VolumeFiles which) {
  std::vector<std::string> items;
  for (const vs::VolumeFormat& f : vs::volumeFormats())
    if (takes(f, which))
      items.push_back(fmt::format(
          "{} ({}{})", vs::joinOr(f.extensions, ", "), f.name,
          which != VolumeFiles::Readable && f.sink ? ", streamed while voxelizing" : ""));
  return vs::joinOr(items);
}

void addCompressionOption(CLI::App& command, std::string& value) {
  const vs::FormatOption option = vs::compressionOption();
  command
      .add_option("--compression", value,
                  fmt::format("How hard the output is compressed ({}): fast, default, best, or "
                              "a level 1-9. Default: default",
                              vs::joinOr(vs::formatsWithOption(option.key))))
      ->check(CLI::IsMember(option.values));
}

}  // namespace vs_cli
