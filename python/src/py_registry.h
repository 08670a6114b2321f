// The library's registries as Python sees them: the names the keyword
// arguments take, for docstrings (built here, not copied) and for
// volsample._registry(), which the tests compare with __init__.pyi.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

namespace vs_python {

namespace py = pybind11;

/// "\"paper\" (the paper's ...), \"distance\" (...), ... or \"point\" (...)":
/// each name quoted, with its one-line help.
std::string modelChoicesDoc();
std::string kernelChoicesDoc();
/// "\"uint8\", \"uint16\" or \"float32\"".
std::string dtypeNamesDoc();
/// ".nrrd, .nii, .nii.gz, .hdr, .hdr.gz, .vdb": what load() reads or save() writes.
std::string extensionsDoc(bool writable);
/// "NRRD, NIfTI-1 or OpenVDB": the formats with a "compression" option.
std::string compressedFormatsDoc();

/// volsample._core._registry(): {"models": [...], "kernels": [...], "dtypes": [...],
/// "read_extensions": [...], "write_extensions": [...]}, in registry order.
void bindRegistry(py::module_& m);

}  // namespace vs_python
