#include "py_registry.h"

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <vector>

#include "volsample/core/strings.h"
#include "volsample/core/volume.h"
#include "volsample/filters/filter.h"
#include "volsample/io/volume_formats.h"
#include "volsample/models/model.h"
#include "volsample/render/reconstruction.h"
#include "volsample/voxelize/provenance.h"

namespace vs_python {

namespace {

std::vector<std::string> dtypeNames() {
  std::vector<std::string> out;
  for (vs::DType t : {vs::DType::UInt8, vs::DType::UInt16, vs::DType::Float32})
    out.emplace_back(vs::dtypeName(t));
  return out;
}

std::vector<std::string> extensions(bool writable) {
  std::vector<std::string> out;
  for (const vs::VolumeFormat& f : vs::volumeFormats())
    if (writable ? bool(f.write) : bool(f.read))
      out.insert(out.end(), f.extensions.begin(), f.extensions.end());
  return out;
}

}  // namespace

std::string modelChoicesDoc() { return vs::choicesOf(vs::modelInfos(), "\""); }
std::string kernelChoicesDoc() { return vs::choicesOf(vs::kernelInfos(), "\""); }

std::string dtypeNamesDoc() {
  std::vector<std::string> quoted;
  for (const std::string& n : dtypeNames()) quoted.push_back("\"" + n + "\"");
  return vs::joinOr(quoted);
}

std::string extensionsDoc(bool writable) { return vs::joinOr(extensions(writable), ", "); }

std::string compressedFormatsDoc() { return vs::joinOr(vs::formatsWithOption("compression")); }

void bindRegistry(py::module_& m) {
  m.def(
      "_registry",
      [] {
        py::dict d;
        d["models"] = vs::namesOf(vs::modelInfos());
        d["kernels"] = vs::namesOf(vs::kernelInfos());
        d["dtypes"] = dtypeNames();
        d["reconstructions"] = vs::namesOf(vs::reconstructionInfos());
        d["read_extensions"] = extensions(false);
        d["write_extensions"] = extensions(true);
        // The volsample_* metadata keys Python reads or writes itself.
        py::dict keys;
        keys["model"] = std::string(vs::kModelKey);
        keys["filter"] = std::string(vs::kFilterKey);
        keys["radius"] = std::string(vs::kFilterRadiusKey);
        keys["sigma"] = std::string(vs::kFilterSigmaKey);
        keys["region"] = std::string(vs::kRegionKey);
        d["provenance_keys"] = keys;
        return d;
      },
      "The names the library's registries hold (models, kernels, dtypes, reconstructions, file "
      "extensions), in "
      "registry order, and the provenance metadata keys Python uses; for tests and tools.");
}

}  // namespace vs_python
