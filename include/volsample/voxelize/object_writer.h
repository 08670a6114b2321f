// How one object's densities get into the output: prepared once, written slab
// by slab (voxel_sink.h).
//
// Contract. An ObjectWriter is made for one top-level object, one grid, one
// output region and one model. reach() is the part of the region the object
// can change (its bounds dilated by the filter support); write() adds the
// object to a slab of the output (union by maximum, quantized to the slab's
// dtype) over reach() ∩ slab.box and touches nothing else. A voxel's value
// depends only on the object and the voxel's global index, never on the
// region or the slab, so a region is bit-identical to that block of the whole
// grid. write() is called from one thread and runs parallel inside; its
// result is the same for any thread count.
//
// Each writer declares which pass writes its object (mode()): the generic
// brick writer (src/voxelize/brick_writer.h) classifies bricks by distance and
// asks the density model along voxel rows, which the voxelizer's tiled pass
// does for all such objects at once (WriteMode::Tiled); a shape with a faster
// way offers it through Shape::fastWriter() (a mesh's narrow band,
// mesh_voxelizer.h), written on its own (WriteMode::Own). The voxelizer itself
// knows no concrete shape or writer type.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "volsample/core/grid.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs {

class ObjectDensity;
class Eq1Tables;
struct Object;
enum class Model;

struct VoxelizeStats {
  std::uint64_t bandVoxels = 0;      // voxels evaluated by the model
  std::uint64_t interiorVoxels = 0;  // voxels filled as deep inside
  std::uint64_t skippedBricks = 0;

  VoxelizeStats& operator+=(const VoxelizeStats& o) {
    bandVoxels += o.bandVoxels;
    interiorVoxels += o.interiorVoxels;
    skippedBricks += o.skippedBricks;
    return *this;
  }
};

/// What a writer is made for. Everything is borrowed and outlives the writer.
struct WriterContext {
  const Grid* grid = nullptr;
  IndexBox region;  // the output's voxels (within grid->box())
  Model model;
  const ObjectDensity* density = nullptr;
  const Eq1Tables* tables = nullptr;
  /// The `cell` filter under a model other than point: the cell writer
  /// (src/voxelize/cell_writer.h) writes `object`, whatever its shape, and
  /// `density` may be null (the cell asks no density model).
  bool cell = false;
  const Object* object = nullptr;
};

/// Which pass of the voxelizer writes an object (pass_plan.h).
enum class WriteMode {
  /// The generic brick writer's object: batched with the other such objects
  /// in the tiled pass (src/voxelize/tiled_pass.h), which classifies its
  /// bricks and evaluates its rows exactly as write() does. write() still
  /// writes it alone (labels, fractions).
  Tiled,
  /// Only through its own write(), slab by slab (a shape's fast writer).
  Own,
};

class ObjectWriter {
 public:
  virtual ~ObjectWriter() = default;
  /// Which pass writes this object.
  virtual WriteMode mode() const = 0;
  /// The voxels of the region this object can change (maybe empty).
  virtual IndexBox reach() const = 0;
  /// Adds the object to reach() ∩ slab.box. `progress` gets the fraction of
  /// this call done, from any thread, at most ~100 times.
  virtual VoxelizeStats write(const SlabView& slab,
                              const std::function<void(double)>& progress) = 0;
};

/// The shape's own writer (Shape::fastWriter) for a leaf object; null for a
/// CSG node (its combined shape is only a bound: its children's fast paths do
/// not apply to it) or a shape without one for the context's model.
std::unique_ptr<ObjectWriter> shapeWriter(const WriterContext& context);

/// The cell writer when context.cell, else shapeWriter(context) when there
/// is one, else the generic brick writer.
std::unique_ptr<ObjectWriter> makeObjectWriter(const WriterContext& context);

/// The voxels of `region` within `support` (world units) of `bounds`: what a
/// writer may touch. Empty for empty or non-finite bounds.
IndexBox reachOf(const Grid& grid, const IndexBox& region, const Aabb& bounds, double support);

}  // namespace vs
