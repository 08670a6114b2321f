// volsample.Volume: a vs::Volume shared between Python objects, and the numpy
// views of its voxels.
//
// Contract. A VolumeHandle owns its vs::Volume through a shared_ptr. Every
// numpy array that views the voxels (Volume.data) holds another reference in
// its base capsule, so the view stays valid after the Python Volume is gone and
// the voxels are freed with the last of them. The views are zero-copy: shape
// (nx, ny, nz), Fortran strides (i fastest, as the library stores them), the
// stored dtype (uint8, uint16 or float32), writeable.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "volsample/core/volume.h"

namespace vs_python {

namespace py = pybind11;

/// The library's statistics of the call that made a volume (empty for loaded ones).
struct VolumeStats {
  bool present = false;
  std::uint64_t bandVoxels = 0, interiorVoxels = 0, skippedBricks = 0;
  double setupSeconds = 0.0;     // scene parsing, mesh loading and analysis
  double voxelizeSeconds = 0.0;  // vs::voxelize() itself
  std::vector<std::string> warnings;
};

struct VolumeHandle {
  std::shared_ptr<vs::Volume> volume;
  VolumeStats stats;
  /// voxelize(labels=True / fractions=True): the label volume, and the
  /// per-object densities stacked along z (vs::VoxelizeOptions); null otherwise.
  std::shared_ptr<vs::Volume> labels, fractions;
  std::int64_t objects = 0;
};

/// Takes ownership of `volume` (moved, not copied) and counts it as live.
VolumeHandle makeHandle(vs::Volume&& volume, VolumeStats stats = {});

/// vs::Volume objects owned by Python handles or numpy views (for the tests).
long liveVolumeCount();

/// The numpy dtype of a stored sample type.
py::dtype numpyDtype(vs::DType t);

/// The zero-copy view of the voxels (see the contract above).
py::array dataView(const std::shared_ptr<vs::Volume>& volume);

/// float32 D, a new array of the same shape (Fortran order).
py::array density(const vs::Volume& volume);

/// The 4x4 world-from-index matrix: world = A @ [i, j, k, 1].
py::array affine(const vs::Grid& grid);

/// Volume.from_array: copies `array` (3D; uint8, uint16 and float32 kept,
/// other numeric types as float32) onto the grid that `affine` (or origin and
/// spacing) describes. Throws vs::Error on bad input.
VolumeHandle volumeFromArray(const py::object& array, const py::object& affine,
                             const py::object& origin, const py::object& spacing,
                             const py::object& metadata);

/// Moves a vector into a numpy array of `shape` (C order) that owns it.
template <class T>
py::array arrayOwning(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule base(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owned->data(), base);
}

void bindVolume(py::module_& m);

}  // namespace vs_python
