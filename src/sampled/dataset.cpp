#include "volsample/sampled/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "volsample/error.h"
#include "volsample/io/nifti.h"
#include "volsample/io/nrrd.h"
#include "volsample/sampled/molecule.h"

namespace vs {

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(
      suffix.rbegin(), suffix.rend(), s.rbegin(),
      [](unsigned char a, unsigned char b) { return std::tolower(a) == std::tolower(b); });
}

// Raw stored values of a volume read by io/ (uint8 and uint16 keep their
// integers, everything else arrives as float32).
std::vector<float> rawValues(const Volume& v) {
  const std::size_t n = std::size_t(v.grid().voxelCount());
  std::vector<float> out(n);
  switch (v.dtype()) {
    case DType::UInt8:
      std::copy(v.as<std::uint8_t>(), v.as<std::uint8_t>() + n, out.begin());
      break;
    case DType::UInt16:
      std::copy(v.as<std::uint16_t>(), v.as<std::uint16_t>() + n, out.begin());
      break;
    case DType::Float32:
      std::copy(v.as<float>(), v.as<float>() + n, out.begin());
      break;
  }
  return out;
}

glm::dmat4 affineOf(const Grid& g) {
  glm::dmat4 m(1.0);
  for (int a = 0; a < 3; ++a) {
    m[a][a] = g.spacing[a];
    m[3][a] = g.origin[a];
  }
  return m;
}

}  // namespace

Dataset loadDataset(const std::string& path) {
  Dataset d;
  d.path = path;
  if (endsWith(path, ".nii") || endsWith(path, ".nii.gz") || endsWith(path, ".hdr")) {
    NiftiVolume nv = readNifti(path);
    d.dims = nv.volume.grid().dims;
    d.values = rawValues(nv.volume);
    d.worldFromIndex = nv.worldFromIndex;
    d.transformSource = nv.transformSource;
  } else if (endsWith(path, ".nrrd") || endsWith(path, ".xyz")) {
    // An .xyz file of atoms is simulated on load (molecule.h, default options):
    // the same field `volsample molecule` writes, so Figure 7 needs no pre-step.
    const Volume v = endsWith(path, ".xyz") ? moleculeDensity(readXyz(path)) : readNrrd(path);
    d.dims = v.grid().dims;
    d.values = rawValues(v);
    d.worldFromIndex = affineOf(v.grid());
    d.transformSource = "nrrd";
    if (v.dtype() == DType::UInt8) d.storedRange = {{0.0, 255.0}};
    if (v.dtype() == DType::UInt16) d.storedRange = {{0.0, 65535.0}};
  } else {
    throw Error(fmt::format(
        "{}: unknown volume format (expected .nii, .nii.gz, .hdr, .nrrd or .xyz atoms)", path));
  }
  // A NaN would poison every interpolated value near it and every window.
  for (std::size_t n = 0; n < d.values.size(); ++n) {
    if (!std::isfinite(d.values[n])) {
      const std::size_t nx = std::size_t(d.dims[0]), ny = std::size_t(d.dims[1]);
      throw Error(fmt::format("{}: sample ({}, {}, {}) is {}; volume data must be finite", path,
                              n % nx, (n / nx) % ny, n / (nx * ny), d.values[n]));
    }
  }
  return d;
}

}  // namespace vs

namespace vs {

std::shared_ptr<const Dataset> DatasetCache::get(const std::string& path) {
  for (const auto& d : loaded_)
    if (d->path == path) return d;
  loaded_.push_back(std::make_shared<const Dataset>(loadDataset(path)));
  return loaded_.back();
}

}  // namespace vs
