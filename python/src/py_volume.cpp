#include "py_volume.h"

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cmath>
#include <cstring>

#include "volsample/core/error.h"

namespace vs_python {

using namespace pybind11::literals;

namespace {

std::atomic<long> gLiveVolumes{0};

py::object numpy() { return py::module_::import("numpy"); }

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// Stored sample type for an array's dtype: uint8, uint16 and float32 are kept,
// every other real type becomes float32 (raw values, as for files).
vs::DType storedType(const py::array& a) {
  const char kind = a.dtype().kind();
  const auto size = a.dtype().itemsize();
  if (kind == 'u' && size == 1) return vs::DType::UInt8;
  if (kind == 'u' && size == 2) return vs::DType::UInt16;
  if (kind == 'b' || kind == 'i' || kind == 'u' || kind == 'f') return vs::DType::Float32;
  throw vs::Error(fmt::format("from_array: unsupported dtype {} (expected a real number type)",
                              py::str(a.dtype()).cast<std::string>()));
}

vs::Vec3 vec3(const py::object& value, const char* what, double fallback) {
  if (value.is_none()) return vs::Vec3(fallback);
  const py::array a = numpy().attr("asarray")(value, "dtype"_a = "float64");
  if (a.ndim() == 0) return vs::Vec3(a.cast<double>());
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw vs::Error(fmt::format("from_array: {} must be a number or 3 numbers (got shape {})", what,
                                shapeText(a)));
  const auto* p = static_cast<const double*>(a.data());
  return vs::Vec3(p[0], p[1], p[2]);
}

// The grid of an affine with orthogonal axes (rotated and flipped grids
// keep their directions, grid.h).
vs::Grid gridFromAffine(const py::object& affine, const std::array<std::int64_t, 3>& dims) {
  const py::array a =
      numpy().attr("ascontiguousarray")(affine, "dtype"_a = "float64").cast<py::array>();
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw vs::Error(fmt::format("from_array: affine must be 4x4 (got shape {})", shapeText(a)));
  const auto* m = static_cast<const double*>(a.data());
  auto at = [&](int r, int c) { return m[4 * r + c]; };
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(at(r, c))) throw vs::Error("from_array: affine has a non-finite entry");
  if (at(3, 0) != 0.0 || at(3, 1) != 0.0 || at(3, 2) != 0.0 || at(3, 3) != 1.0)
    throw vs::Error("from_array: affine's last row must be [0, 0, 0, 1]");
  glm::dmat4 w(1.0);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) w[c][r] = at(r, c);
  vs::Grid g;
  if (const std::string why = vs::gridFromMatrix(dims, w, g); !why.empty())
    throw vs::Error(fmt::format("from_array: affine: {}", why));
  return g;
}

}  // namespace

VolumeHandle makeHandle(vs::Volume&& volume, VolumeStats stats) {
  auto* owned = new vs::Volume(std::move(volume));
  ++gLiveVolumes;
  std::shared_ptr<vs::Volume> shared(owned, [](vs::Volume* p) {
    delete p;
    --gLiveVolumes;
  });
  return {std::move(shared), std::move(stats)};
}

long liveVolumeCount() { return gLiveVolumes.load(); }

py::dtype numpyDtype(vs::DType t) {
  switch (t) {
    case vs::DType::UInt8:
      return py::dtype::of<std::uint8_t>();
    case vs::DType::UInt16:
      return py::dtype::of<std::uint16_t>();
    case vs::DType::Float32:
      break;
  }
  return py::dtype::of<float>();
}

py::array dataView(const std::shared_ptr<vs::Volume>& volume) {
  const auto& d = volume->grid().dims;
  const auto size = static_cast<py::ssize_t>(vs::dtypeSize(volume->dtype()));
  std::vector<py::ssize_t> shape{d[0], d[1], d[2]};
  std::vector<py::ssize_t> strides{size, size * d[0], size * d[0] * d[1]};
  // An empty volume has no storage; numpy still wants a pointer.
  static std::uint64_t emptyStorage = 0;
  void* data = volume->byteSize() ? static_cast<void*>(volume->data()) : &emptyStorage;
  auto* owner = new std::shared_ptr<vs::Volume>(volume);
  py::capsule base(owner, [](void* p) { delete static_cast<std::shared_ptr<vs::Volume>*>(p); });
  return py::array(numpyDtype(volume->dtype()), std::move(shape), std::move(strides), data, base);
}

py::array density(const vs::Volume& volume) {
  const auto& d = volume.grid().dims;
  py::array_t<float, py::array::f_style> out({d[0], d[1], d[2]});
  float* dst = out.mutable_data();
  const std::size_t n = static_cast<std::size_t>(volume.grid().voxelCount());
  py::gil_scoped_release released;
  switch (volume.dtype()) {
    case vs::DType::UInt8: {
      const auto* src = volume.as<std::uint8_t>();
      for (std::size_t i = 0; i < n; ++i) dst[i] = float(src[i]) / 255.0f;
      break;
    }
    case vs::DType::UInt16: {
      const auto* src = volume.as<std::uint16_t>();
      for (std::size_t i = 0; i < n; ++i) dst[i] = float(src[i]) / 65535.0f;
      break;
    }
    case vs::DType::Float32:
      if (n) std::memcpy(dst, volume.data(), n * sizeof(float));
      break;
  }
  return out;
}

py::array affine(const vs::Grid& grid) {
  py::array_t<double> a({4, 4});
  auto m = a.mutable_unchecked<2>();
  const glm::dmat4 w = grid.worldFromIndexMatrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = w[c][r];
  return a;
}

VolumeHandle volumeFromArray(const py::object& array, const py::object& affineArg,
                             const py::object& origin, const py::object& spacing,
                             const py::object& metadata) {
  py::array a;
  try {
    a = numpy().attr("asarray")(array).cast<py::array>();
  } catch (const py::error_already_set& e) {
    throw vs::Error(fmt::format("from_array: not an array: {}", e.what()));
  }
  if (a.ndim() != 3)
    throw vs::Error(
        fmt::format("from_array: expected a 3D array (nx, ny, nz), got shape {}", shapeText(a)));
  const vs::DType dtype = storedType(a);
  vs::Grid grid;
  if (!affineArg.is_none()) {
    if (!origin.is_none() || !spacing.is_none())
      throw vs::Error("from_array: give affine, or origin and spacing, not both");
    grid = gridFromAffine(affineArg, {a.shape(0), a.shape(1), a.shape(2)});
  } else {
    grid.origin = vec3(origin, "origin", 0.0);
    grid.spacing = vec3(spacing, "spacing", 1.0);
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(grid.origin[i])) throw vs::Error("from_array: origin must be finite");
      if (!(grid.spacing[i] > 0.0 && std::isfinite(grid.spacing[i])))
        throw vs::Error(
            fmt::format("from_array: spacing must be positive (got {:g})", grid.spacing[i]));
    }
  }
  for (int i = 0; i < 3; ++i) grid.dims[i] = a.shape(i);

  const py::array f =
      numpy().attr("asfortranarray")(a, "dtype"_a = numpyDtype(dtype)).cast<py::array>();
  vs::Volume volume;
  try {
    volume = vs::Volume(grid, dtype);  // checks the dims and the allocation
  } catch (const vs::Error& e) {
    throw vs::Error(fmt::format("from_array: {}", e.what()));
  }
  if (volume.byteSize()) {
    py::gil_scoped_release released;
    std::memcpy(volume.data(), f.data(), volume.byteSize());
  }
  if (!metadata.is_none()) {
    for (auto [k, v] : metadata.cast<py::dict>())
      volume.metadata()[py::str(k).cast<std::string>()] = py::str(v).cast<std::string>();
  }
  return makeHandle(std::move(volume));
}

void bindVolume(py::module_& m) {
  py::class_<VolumeHandle>(m, "Volume", R"doc(
A dense volume: a grid (dims, origin, spacing) and its voxels.

Voxel (i, j, k) is centred at origin + spacing * (i, j, k), and i varies
fastest in memory. Made by voxelize(), voxelize_mesh(), load() or
Volume.from_array(); nothing here copies the voxels unless it says so.

Attributes:
    data: the stored voxels as a numpy array (no copy), shape (nx, ny, nz),
        data[i, j, k] = voxel (i, j, k), dtype uint8, uint16 or float32.
    affine: (4, 4) float64, world = affine @ [i, j, k, 1].
    metadata: dict of str -> str, the file header's key/value pairs.
    shape, dtype, origin, spacing, nbytes, stats.
)doc")
      .def_property_readonly(
          "data", [](const VolumeHandle& h) { return dataView(h.volume); },
          R"doc(The stored voxels as a numpy array, without a copy.

Shape (nx, ny, nz), indexed data[i, j, k] (Fortran strides: i fastest, as
stored), the stored dtype (uint8 = round(255 D), uint16 = round(65535 D),
float32 = D; volumes loaded from files of other types are float32 with the
raw values). Writeable: changes are changes to the volume (save() writes
them). The array keeps the voxels alive after the Volume object is gone;
np.asarray(vol.data) never copies.)doc")
      .def_property_readonly(
          "labels",
          [](const VolumeHandle& h) -> py::object {
            if (!h.labels) return py::none();
            return dataView(h.labels);
          },
          R"doc(voxelize(..., labels=True): the label volume as a numpy array (no copy),
shape (nx, ny, nz), uint8 (uint16 from 256 objects): 1 + the index of the
top-level object with the largest density where that density is at least 0.5,
else 0. None otherwise.)doc")
      .def_property_readonly(
          "fractions",
          [](const VolumeHandle& h) -> py::object {
            if (!h.fractions) return py::none();
            const auto& d = h.volume->grid().dims;
            // Object o's voxels are z slices [o nz, (o + 1) nz): a Fortran-order 4D view.
            return dataView(h.fractions)
                .attr("reshape")(py::make_tuple(d[0], d[1], d[2], h.objects), "order"_a = "F");
          },
          R"doc(voxelize(..., fractions=True): each top-level object's densities as a
numpy array (no copy) of shape (nx, ny, nz, objects) in the stored dtype,
fractions[..., o] being object o alone. None otherwise.)doc")
      .def(
          "density", [](const VolumeHandle& h) { return density(*h.volume); },
          R"doc(The densities D as a new float32 array (a copy), same shape as data.

uint8 values are divided by 255, uint16 by 65535; float32 volumes are copied
as they are.)doc")
      .def_property_readonly(
          "affine", [](const VolumeHandle& h) { return affine(h.volume->grid()); },
          "(4, 4) float64 array: world = affine @ [i, j, k, 1] (a new array each time).")
      .def_property(
          "metadata",
          [](const VolumeHandle& h) {
            py::dict d;
            for (const auto& [k, v] : h.volume->metadata()) d[py::str(k)] = py::str(v);
            return d;
          },
          [](VolumeHandle& h, const py::dict& d) {
            std::map<std::string, std::string> md;
            for (auto [k, v] : d)
              md[py::str(k).cast<std::string>()] = py::str(v).cast<std::string>();
            h.volume->metadata() = std::move(md);
          },
          R"doc(dict of str -> str: the header's key/value pairs (model, filter,
per-object thresholds for voxelized volumes). Reading returns a copy; assign
a dict to replace them (values are converted with str()).)doc")
      .def_property_readonly(
          "shape",
          [](const VolumeHandle& h) {
            const auto& d = h.volume->grid().dims;
            return py::make_tuple(d[0], d[1], d[2]);
          },
          "(nx, ny, nz): the grid's dimensions.")
      .def_property_readonly(
          "dtype", [](const VolumeHandle& h) { return numpyDtype(h.volume->dtype()); },
          "numpy dtype of the stored voxels: uint8, uint16 or float32.")
      .def_property_readonly(
          "origin",
          [](const VolumeHandle& h) {
            const vs::Vec3 o = h.volume->grid().origin;
            return py::make_tuple(o.x, o.y, o.z);
          },
          "World position (x, y, z) of the centre of voxel (0, 0, 0).")
      .def_property_readonly(
          "spacing",
          [](const VolumeHandle& h) {
            const vs::Vec3 s = h.volume->grid().spacing;
            return py::make_tuple(s.x, s.y, s.z);
          },
          "Voxel size (sx, sy, sz) in world units.")
      .def_property_readonly(
          "nbytes", [](const VolumeHandle& h) { return h.volume->byteSize(); },
          "Bytes of voxel storage.")
      .def_property_readonly(
          "stats",
          [](const VolumeHandle& h) -> py::object {
            if (!h.stats.present) return py::none();
            py::dict d;
            d["band_voxels"] = h.stats.bandVoxels;
            d["interior_voxels"] = h.stats.interiorVoxels;
            d["skipped_bricks"] = h.stats.skippedBricks;
            d["setup_seconds"] = h.stats.setupSeconds;
            d["voxelize_seconds"] = h.stats.voxelizeSeconds;
            d["warnings"] = h.stats.warnings;
            return d;
          },
          R"doc(For volumes made by voxelize()/voxelize_mesh(): a dict with the
library's counts and timings (band_voxels, interior_voxels, skipped_bricks,
setup_seconds: scene/mesh preparation, voxelize_seconds: the voxelizer itself,
warnings: the non-fatal input problems); None for loaded volumes.)doc")
      .def_static("from_array", &volumeFromArray, py::arg("array"), py::arg("affine") = py::none(),
                  py::kw_only(), py::arg("origin") = py::none(), py::arg("spacing") = py::none(),
                  py::arg("metadata") = py::none(),
                  R"doc(A Volume holding a copy of a 3D numpy array.

Args:
    array: (nx, ny, nz) array, array[i, j, k] = voxel (i, j, k). uint8, uint16
        and float32 are kept (uint8/uint16 then mean round(255 D) /
        round(65535 D)); any other real dtype is stored as float32.
    affine: optional (4, 4) world-from-index matrix (as nibabel's img.affine);
        it must be axis-aligned (a diagonal 3x3 part with positive spacing).
    origin: instead of affine: the world position of voxel (0, 0, 0)
        (3 numbers; default 0).
    spacing: instead of affine: voxel size, a number or 3 numbers (default 1).
    metadata: optional dict of header key/values (str() of keys and values).

Raises:
    volsample.Error: not a 3D real array, a bad affine, or too large.)doc")
      .def(
          "__array__",
          [](const VolumeHandle& h, const py::object& dtype) -> py::object {
            py::object view = dataView(h.volume);
            if (dtype.is_none()) return view;
            return view.attr("astype")(dtype, "copy"_a = false);
          },
          py::arg("dtype") = py::none(), "np.asarray(vol) is vol.data (no copy).")
      .def("__repr__", [](const VolumeHandle& h) {
        const vs::Grid& g = h.volume->grid();
        return fmt::format(
            "<volsample.Volume {}x{}x{} {} origin ({:g}, {:g}, {:g}) spacing "
            "({:g}, {:g}, {:g})>",
            g.dims[0], g.dims[1], g.dims[2], vs::dtypeName(h.volume->dtype()), g.origin.x,
            g.origin.y, g.origin.z, g.spacing.x, g.spacing.y, g.spacing.z);
      });
}

}  // namespace vs_python
