// Triangles as three corners each: what a polyhedral solid gives the `cell`
// filter (Shape::boundaryTriangles, voxelize/cell_polyhedron.h). An array the
// size of a mesh that lives for a moment, so it is on huge pages
// (large_allocator.h).
#pragma once

#include <array>
#include <vector>

#include "volsample/core/large_allocator.h"
#include "volsample/core/math.h"

namespace vs {

using TriangleList = std::vector<std::array<Vec3, 3>, LargeAllocator<std::array<Vec3, 3>>>;

}  // namespace vs
