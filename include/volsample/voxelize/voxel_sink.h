// Where the voxelizer's output goes.
//
// Contract. The voxelizer walks the output region (the whole grid, or the
// `--region` block) in z-slabs, in increasing z. For each slab it asks the
// sink for a zero-filled dense buffer covering the region's full x and y
// extent and the slab's z range, writes every object into it (union by
// maximum, values quantized to the dtype), and hands it back with commit().
// Slabs are acquired and committed one at a time, from the calling thread;
// the buffer may be reused by the next acquire(). The result's metadata
// (model, filter, per-object thresholds) is known before the first slab and
// comes with begin(), so a streaming sink can write a file's header first.
//
// Sinks:
//   - DenseSink: the whole region in one slab, straight into a Volume (the
//     default output, and what `voxelize()` returns);
//   - sparse and streaming sinks (io/): a slab a few voxels deep through a
//     reused buffer, converted (OpenVDB leaves and tiles) or written out as it
//     completes, so the dense grid is never allocated and peak memory follows
//     the slab and the band, not N^3.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "volsample/core/grid.h"
#include "volsample/core/volume.h"

namespace vs {

/// A dense block of output voxels: global voxel indices `box` of the scene's
/// grid, stored i fastest with the box's own dims.
struct SlabView {
  IndexBox box;
  DType dtype = DType::UInt8;
  std::uint8_t* data = nullptr;

  template <class T>
  T* as() const {
    return reinterpret_cast<T*>(data);
  }
  /// Linear offset (in samples) of global voxel (i, j, k), which must lie in box.
  std::size_t offset(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::size_t>(
        (i - box.lo[0]) + box.size(0) * ((j - box.lo[1]) + box.size(1) * (k - box.lo[2])));
  }
};

class VoxelSink {
 public:
  virtual ~VoxelSink() = default;

  /// Called once, before any slab: the scene's grid, the part of it that is
  /// written (non-empty, within grid.box()), the stored sample type and the
  /// result's key/value metadata.
  virtual void begin(const Grid& grid, const IndexBox& region, DType dtype,
                     const std::map<std::string, std::string>& metadata) = 0;
  /// z slices per slab the sink wants; 0 = the whole region in one slab.
  virtual std::int64_t slabDepth() const = 0;
  /// A zero-filled buffer for `box` (the region's x and y range, a z range).
  virtual SlabView acquire(const IndexBox& box) = 0;
  /// Every object has been written into `slab` (the view acquire() returned).
  virtual void commit(const SlabView& slab) = 0;
  /// After the last slab. A file sink completes (and atomically renames) here.
  virtual void finish() = 0;
};

/// The dense sink: one slab, the whole region, into a Volume on the region's
/// grid (Grid::subGrid) that carries the metadata.
class DenseSink : public VoxelSink {
 public:
  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override;
  std::int64_t slabDepth() const override { return 0; }
  SlabView acquire(const IndexBox& box) override;
  void commit(const SlabView&) override {}
  void finish() override {}

  Volume& volume() { return volume_; }
  Volume release() { return std::move(volume_); }

 private:
  IndexBox region_;
  Volume volume_;
};

/// Passes everything on to another sink and hands the middle z slice of the
/// region (as a one-slice Volume on its own grid) to a callback as soon as
/// the slab holding it is committed: a preview of any output, sparse or not.
class SliceTap : public VoxelSink {
 public:
  explicit SliceTap(VoxelSink& next) : next_(next) {}
  void onSlice(std::function<void(const Volume&)> callback) { callback_ = std::move(callback); }

  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override;
  std::int64_t slabDepth() const override { return next_.slabDepth(); }
  SlabView acquire(const IndexBox& box) override { return next_.acquire(box); }
  void commit(const SlabView& slab) override;
  void finish() override { next_.finish(); }

 private:
  VoxelSink& next_;
  std::function<void(const Volume&)> callback_;
  Grid grid_;
  IndexBox region_;
};

}  // namespace vs
