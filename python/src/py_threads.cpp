// volsample._core.ThreadLimit: `with ThreadLimit(n):` bounds every library
// call in the process (voxelizers, writers' parallel gzip) to n threads, as
// the `threads=` argument does for one call. volsample.distributed wraps its
// tasks in it so a Dask worker never runs more library threads than it has
// Dask threads (docs/DISTRIBUTED.md, "Threads").
#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <pybind11/pybind11.h>

#include <memory>

#include "py_args.h"
#include "volsample/core/error.h"

namespace vs_python {

namespace {

struct ThreadLimit {
  int threads = 0;
  std::unique_ptr<tbb::global_control> control;
};

}  // namespace

void bindThreadLimit(py::module_& m) {
  py::class_<ThreadLimit>(m, "ThreadLimit", R"doc(
Context manager: at most `threads` library threads in this process while it
is entered (tbb::global_control; with several limits at once the smallest
holds). 0 leaves the limit to the machine's cores.)doc")
      .def(py::init([](const py::object& threads) {
             ThreadLimit t;
             t.threads = threadsArg(threads);
             return t;
           }),
           py::arg("threads"))
      .def("__enter__",
           [](ThreadLimit& t) -> ThreadLimit& {
             if (t.control) throw vs::Error("ThreadLimit: already entered");
             if (t.threads > 0)
               t.control = std::make_unique<tbb::global_control>(
                   tbb::global_control::max_allowed_parallelism, std::size_t(t.threads));
             return t;
           })
      .def("__exit__", [](ThreadLimit& t, const py::args&) {
        t.control.reset();
        return false;
      });
}

}  // namespace vs_python
