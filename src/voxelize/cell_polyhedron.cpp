// PLACEHOLDER while the exact integrator is being written (issue 20): this
// file is replaced before any release; it throws so nothing can use it.
#include "volsample/voxelize/cell_polyhedron.h"

#include "volsample/core/error.h"

namespace vs {

struct PolyhedronCells::Impl {};

PolyhedronCells::PolyhedronCells(std::vector<IndexTriangle>) : impl_(std::make_unique<Impl>()) {
  throw Error("PolyhedronCells: not built yet");
}
PolyhedronCells::~PolyhedronCells() = default;
PolyhedronCells::PolyhedronCells(PolyhedronCells&&) noexcept = default;
PolyhedronCells& PolyhedronCells::operator=(PolyhedronCells&&) noexcept = default;
IndexBox PolyhedronCells::reach() const { return {}; }
void PolyhedronCells::fill(const IndexBox&, std::span<double>) const {}

}  // namespace vs
