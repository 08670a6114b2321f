// The `cell` filter's object writer (object_writer.h; docs/PARTIAL_VOLUMES.md):
// each voxel gets D = |cell ∩ object| / |cell|, the voxel's own cell being
// the parallelepiped the grid's spacing (and directions) span around its
// centre. Internal to src/voxelize; makeObjectWriter() returns it when
// WriterContext::cell is set (the cell filter under any model but point).
//
// Contract. reach() is the object's bounds dilated by one cell (not the filter
// radius). write() adds D to the slab by maximum, quantized as every writer
// quantizes (quantizeAs: uint8 round(255 D), uint16 round(65535 D), float32
// D), in parallel over brick rows (oneTBB), each voxel from one task. D
// depends only on the object and the voxel's global index, so the output is
// the same bits for any --threads, slab or --region.
//   - A polyhedral leaf (Shape::boundaryTriangles true: boxes, polygons with
//     thickness, meshes, their transforms): the triangles are mapped into index
//     space by the grid's inverse affine (anisotropic spacing, oriented and
//     reflecting grids: a reflection swaps two vertices so the normals stay
//     outward) and PolyhedronCells (cell_polyhedron.h) gives D exactly.
//   - A sphere: in the grid's own frame, ballBoxFraction (cell_sphere.h) for
//     the cells its surface may cross, classified as below.
//   - Anything else (curved primitives, CSG nodes): in the grid's own frame,
//     where a cell is an axis-aligned box, each 8x4x4 brick and then each
//     cell is classified by the signed distance at its centre against its
//     half diagonal (0 or 1 with no work: the signed distance is exact, or a
//     bound for CSG); only the cells the surface may cross are integrated
//     (cell_quadrature.h), within kCellTolerance (CSG: kCellCsgTolerance).
//   - Sampled data (a `volume` object, or a CSG node over one) is refused
//     with a vs::Error: its density is a reconstruction, not a solid.
#pragma once

#include <functional>
#include <memory>
#include <optional>

#include "volsample/models/object.h"
#include "volsample/voxelize/cell_polyhedron.h"
#include "volsample/voxelize/object_writer.h"

namespace vs::voxelize_detail {

class CellWriter final : public ObjectWriter {
 public:
  /// Throws vs::Error for sampled data.
  explicit CellWriter(const WriterContext& context);
  ~CellWriter() override;

  WriteMode mode() const override { return WriteMode::Own; }
  IndexBox reach() const override { return reach_; }
  VoxelizeStats write(const SlabView& slab, const std::function<void(double)>& progress) override;

  /// The object in the grid's own frame (where frameGrid() is axis-aligned),
  /// for the quadrature of overlapping objects (labels and fractions).
  const Shape& frameShape() const { return *frame_.shape; }
  const Grid& frameGrid() const { return frameGrid_; }
  /// Whether D comes from PolyhedronCells (exact) rather than quadrature.
  bool polyhedral() const { return poly_ != nullptr; }
  /// The quadrature's error bound per cell.
  double tolerance() const { return tolerance_; }

 private:
  template <class T>
  VoxelizeStats writeQuadrature(const SlabView& slab, const IndexBox& box,
                                const std::function<void(double)>& progress) const;
  template <class T>
  VoxelizeStats writePolyhedral(const SlabView& slab, const IndexBox& box,
                                const std::function<void(double)>& progress) const;

  Grid frameGrid_;
  Object frame_;  // the object in frameGrid_'s frame
  IndexBox reach_;
  double tolerance_;
  std::unique_ptr<PolyhedronCells> poly_;
  struct Ball {
    Vec3 centre;
    double radius;
  };
  std::optional<Ball> ball_;  // a sphere leaf: cell_sphere.h instead of the 2D quadrature
};

/// The centre of cell (i, j, k) in an axis-aligned grid's frame, the one
/// expression every cell-filter path uses.
inline Vec3 cellCentre(const Grid& g, std::int64_t i, std::int64_t j, std::int64_t k) {
  return Vec3(g.origin.x + g.spacing.x * double(i), g.origin.y + g.spacing.y * double(j),
              g.origin.z + g.spacing.z * double(k));
}

}  // namespace vs::voxelize_detail
