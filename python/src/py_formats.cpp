// volsample._core._formats(): the C++ registry of volume formats
// (io/volume_formats.h), so that the Python side (volsample/formats.py) takes
// its extensions from there instead of a copied list; _zarr_shape(): a Zarr
// array's (nx, ny, nz) from its .zarray alone (vs.load checks a region with it).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "volsample/io/volume_formats.h"
#include "volsample/io/zarr.h"

namespace py = pybind11;

namespace vs_python {

void bindFormats(py::module_& m) {
  m.def(
      "_formats",
      [] {
        py::list out;
        for (const vs::VolumeFormat& f : vs::volumeFormats())
          out.append(py::make_tuple(f.name, py::tuple(py::cast(f.extensions)), bool(f.write)));
        return out;
      },
      R"doc(The volume formats of the C++ registry, in its order: a list of
(name, extensions, writable), e.g. ("NRRD", (".nrrd",), True). Extensions are
lower case with the dot.)doc");
  m.def(
      "_zarr_shape",
      [](const std::string& path) {
        const auto d = vs::readZarrDims(path, false);
        return py::make_tuple(d[0], d[1], d[2]);
      },
      py::arg("path"), "A Zarr array's shape (nx, ny, nz), from its .zarray alone.");
}

}  // namespace vs_python
