// The mesh narrow band's scatter (mesh_voxelizer.h, step 2): each triangle
// writes its squared distance into the voxels of one slice that lie within
// the band radius of it, keeping per voxel the smallest value and its
// triangle. Internal to src/mesh: mesh_voxelizer.cpp owns the pass and the
// per-thread buffers and calls scatterTriangle once per (triangle, slice).
//
// The work splits in three by how often it changes:
//   * TriangleSetup: what depends on the triangle only (edges, normals, the
//     yz projection, the row range), built once per triangle and bin of
//     slices and reused by each slice the triangle reaches;
//   * the row setup: which voxels of a row are within reach (the triangle
//     seen along x and the slab |n . (p - a)| < rb), computed eight rows at
//     a time;
//   * the voxel loop: the branch-free point-triangle distance, four voxels
//     at a time (eight with AVX2).
// Both are written once (band_scatter_lanes.h) on a register type's
// overloaded operations, for each kernel's registers.
// Every quantity is computed by the same operations in the same order as a
// scalar evaluation would (IEEE add, multiply, divide and sqrt are exact per
// lane, and minima and maxima take their operands in std::min's order), so
// the result does not depend on how the work was grouped.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/filters/density_table.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/models/model.h"

namespace vs::mesh_detail {

constexpr int kGroup = 8;   // z slices per bin of triangles
constexpr int kChunk = 64;  // voxels per bit of SliceBuffers::touched

// floor / ceil to an index, clamped first so that vertices far outside the
// grid convert without overflow.
inline std::int64_t floorIndex(double v) {
  return static_cast<std::int64_t>(std::floor(std::clamp(v, -1e15, 1e15)));
}
inline std::int64_t ceilIndex(double v) {
  return static_cast<std::int64_t>(std::ceil(std::clamp(v, -1e15, 1e15)));
}

struct BandPass {
  const MeshShape* mesh;
  NarrowBandRule rule;  // the model's (models/model.h)
  Grid g;
  IndexBox reach;  // the voxels this mesh can change (region ∩ dilated bounds)
  double u;        // voxel unit (world)
  float rb;        // band radius, voxel units
  Vec3 scale;      // voxel spacing in voxel units
  const DensityTable* H = nullptr;
  const std::vector<DensityTable>* entity = nullptr;  // paper model (ObjectDensity's)
  Aabb box;                                           // the mesh's bounds (world)
};

// One triangle's slice-independent terms (voxel units, the scatter's frame).
struct TriangleSetup {
  float v[3][3];  // corners; edge q runs from v[q] to v[(q + 1) % 3]
  float e[3][3];  // edge vectors
  float n[3];     // unit normal
  float m[3][3];  // inward edge normals N x e_q
  float ee[3];    // |e_q|^2
  float il[3];    // 1 / |e_q|^2
  float area2;    // twice the signed area of the yz projection
  float xlo0, xhi0, txlo, txhi;
  std::int64_t j0, j1;  // rows of the reach within rb of the triangle's y extent
  bool skip;            // degenerate (no normal): writes nothing
};

TriangleSetup setupTriangle(const BandPass& P, const glm::vec3& A, const glm::vec3& B,
                            const glm::vec3& C);

// Per-thread slice buffers over the writer's reach in x and y (kept across
// slabs: they are reset where they were touched, never reallocated).
struct SliceBuffers {
  std::vector<float> d2;  // per voxel of the slice: smallest squared distance (voxel units)
  std::vector<int> tri;   // and its triangle
  // Per row: which chunks of kChunk voxels a triangle touched (bit c of word
  // c / 64 of the row's `words`), so a row is scanned where the band is, not
  // across the interior between its two sides.
  std::vector<std::uint64_t> touched;
  std::size_t words = 0;
  std::vector<int> bandX;  // per row: band voxels and their sides
  std::vector<unsigned char> bandIn;
  // The setups of the bin of slices last scattered (bin index, -1 for none),
  // in the bin's order.
  std::int64_t setupBin = -1;
  std::vector<TriangleSetup> setups;
};

// Step 2 for triangle t (set up as S) on slice k.
void scatterTriangle(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                     SliceBuffers& buf);
// The kernels it chooses between: AVX2 (false, doing nothing, where the CPU
// or the compiler has none) and the baseline SSE2 one.
bool scatterTriangleAvx2(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                         SliceBuffers& buf);
void scatterTriangleSse2(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                         SliceBuffers& buf);
// The same, one row and one voxel at a time: what the vector path computes,
// lane for lane (the path of builds without SSE2; the tests compare them).
void scatterTriangleOneByOne(const BandPass& P, const TriangleSetup& S, int t, std::int64_t k,
                             SliceBuffers& buf);

}  // namespace vs::mesh_detail
