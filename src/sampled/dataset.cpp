#include "volsample/sampled/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "volsample/core/error.h"
#include "volsample/core/strings.h"
#include "volsample/io/nifti.h"
#include "volsample/io/volume_formats.h"
#include "volsample/sampled/molecule.h"

namespace vs {

namespace {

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

}  // namespace

Dataset loadDataset(const std::string& path) {
  Dataset d;
  d.path = path;
  const std::string name = lower(path);  // extensions are case-insensitive
  if (isNiftiPath(path)) {
    // Its own path: a rotated affine lives only in worldFromIndex.
    NiftiVolume nv = readNifti(path);
    d.dims = nv.volume.grid().dims;
    d.values = rawValues(nv.volume);
    d.worldFromIndex = nv.worldFromIndex;
    d.transformSource = nv.transformSource;
  } else {
    // An .xyz file of atoms is simulated on load (molecule.h, default options):
    // the same field `volsample molecule` writes, so Figure 7 needs no pre-step.
    // Everything else is a volume file of the registry (.nrrd, .vdb, ...).
    const bool atoms = endsWith(name, ".xyz");
    const VolumeFormat* format = atoms ? nullptr : findVolumeFormat(path);
    if (!atoms && !format) {
      std::string known;
      for (const VolumeFormat& f : volumeFormats())
        for (const std::string& e : f.extensions) known += e + ", ";
      throw Error(fmt::format("{}: unknown volume format (expected {}or .xyz atoms)", path, known));
    }
    const Volume v = atoms ? moleculeDensity(readXyz(path)) : format->read(path);
    d.dims = v.grid().dims;
    d.values = rawValues(v);
    d.worldFromIndex = v.grid().worldFromIndexMatrix();
    d.transformSource = atoms ? "xyz" : format->extensions.front().substr(1);  // "nrrd", "vdb"
    if (v.dtype() == DType::UInt8) d.storedRange = {{0.0, 255.0}};
    if (v.dtype() == DType::UInt16) d.storedRange = {{0.0, 65535.0}};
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
