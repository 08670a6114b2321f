// The narrow-band path for a top-level mesh object (docs/MESHES.md): the
// generic voxelizer asks the shape for a distance per voxel (a BVH search and,
// near open edges, a winding number each), which is slow for meshes. Here,
// as in OpenVDB's mesh-to-volume, each triangle scatters its distance over its
// dilated voxel box instead, one z slice at a time. MeshShape::fastWriter()
// offers it to the voxelizer as an ObjectWriter (object_writer.h):
//   1. once: the triangles that reach the output region are binned by the
//      groups of slices their box (dilated by the band radius) covers;
//   2. per slice, every triangle updates the smallest squared distance and the
//      closest triangle of the voxels in its box (single precision, a
//      branch-free loop along x that the compiler vectorizes; ties keep the
//      lowest triangle index, so the result does not depend on the order of
//      work);
//   3. each band voxel (closer than the band radius) takes the exact closest
//      point of its triangle (double), the sign of the mesh (MeshShape::inside:
//      pseudo-normals, winding numbers near open edges) and its model density;
//   4. the voxels between band voxels along a row are filled from the sides
//      of the band voxels around them, with no distance work; only where the
//      two ends disagree (a row through a hole) does each voxel get a winding
//      number query. A row the surface does not cross takes the side of the
//      row before it.
// Slices are independent tasks that each write their own voxels, so the
// output is identical for any thread count, and every step works on global
// voxel indices clipped to the region, so a region (or a slab) is the block
// of the whole grid's result. Memory beyond the output: one slice of the
// region's distances and triangle indices per thread, and the bins.
#pragma once

#include <functional>

#include "volsample/filters/eq1_tables.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/models/density_model.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {

/// Writes `mesh` into `volume` (union by maximum) under `model` through the
/// narrow-band writer (benchmarks and tests; the voxelizer uses fastWriter). Supports the distance,
/// paper and point models; returns false, writing nothing, for the exact model.
bool voxelizeMeshInto(Volume& volume, const MeshShape& mesh, Model model,
                      const ObjectDensity& density, const Eq1Tables& tables,
                      const std::function<void(double)>& progress, VoxelizeStats& stats);

}  // namespace vs
