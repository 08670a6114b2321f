// The per-object outputs (VoxelizeOptions::labels, ::fractions), the third
// and fourth write paths beside the main output: each object is written by its
// own writer into a float scratch slab and merged from there. Internal to
// src/voxelize.
#pragma once

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/core/large_allocator.h"
#include "volsample/core/zeroed_buffer.h"
#include "volsample/voxelize/voxel_sink.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs::voxelize_detail {

// Labels and fractions (VoxelizeOptions): each object is written into a
// float scratch slab, then merged into the output (by maximum, quantized as
// the writers quantize, so its bytes do not change), its fractions and the
// labels. Merging costs about what writing the object costs.
struct ObjectScratch {
  // Each call makes a region's worth of floats, so they live on huge pages
  // (large_allocator.h) and are not zeroed twice: repeated calls (Python, the
  // benchmarks) otherwise fault in fresh 4 KiB pages of glibc's trimmed heap
  // every time (12x the labels case's time at 128^3). A slab is zeroed where
  // a writer reaches it (clear), so resizing it leaves its floats unset.
  template <class T>
  struct UnsetOnResize : LargeAllocator<T> {
    template <class U>
    struct rebind {
      using other = UnsetOnResize<U>;
    };
    template <class U>
    void construct(U* p) noexcept {
      ::new (static_cast<void*>(p)) U;
    }
  };
  using Floats = std::vector<float, UnsetOnResize<float>>;
  IndexBox region;    // the outputs' voxels
  ZeroedBuffer best;  // labels: the largest density so far (floats), per region voxel
  IndexBox box;       // the current slab
  Floats data;
  // The cell filter (cell_precedence.h): each object's fractions after the
  // earlier objects' precedence, which the fractions and labels take instead
  // of `data`; labels then go to the largest fraction, the background's included.
  bool cell = false;
  Floats exclusive;

  float* bestFloats() { return reinterpret_cast<float*>(best.data()); }

  void begin(const IndexBox& slab) {
    box = slab;
    data.resize(std::size_t(slab.voxelCount()));
    if (cell) exclusive.resize(data.size());
  }
  // Zero over `reached` (the writer's voxels of the slab) and hand it out.
  SlabView clear(const IndexBox& reached) {
    const SlabView view{box, DType::Float32, reinterpret_cast<std::uint8_t*>(data.data())};
    forRows(reached, [&](std::int64_t j, std::int64_t k) {
      float* row = data.data() + view.offset(reached.lo[0], j, k);
      std::fill(row, row + reached.size(0), 0.0f);
    });
    return view;
  }
  template <class F>
  static void forRows(const IndexBox& b, F&& f) {
    const std::int64_t ny = b.size(1), rows = ny * b.size(2);
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 16), [&](const auto& r) {
      for (std::int64_t q = r.begin(); q != r.end(); ++q) f(b.lo[1] + q % ny, b.lo[2] + q / ny);
    });
  }
  void merge(const IndexBox& reached, std::size_t object, const SlabView& out,
             VoxelizeSummary& summary, bool intoOutput) {
    withSampleType(out.dtype, [&](auto t) {
      mergeAs<decltype(t)>(reached, object, out, summary, intoOutput);
    });
  }
  template <class T>
  void mergeAs(const IndexBox& reached, std::size_t object, const SlabView& out,
               VoxelizeSummary& summary, bool intoOutput) {
    const SlabView view{box, DType::Float32, reinterpret_cast<std::uint8_t*>(data.data())};
    const Grid& lg = summary.labels.grid();
    const std::int64_t nz = region.size(2);
    forRows(reached, [&](std::int64_t j, std::int64_t k) {
      const std::int64_t n = reached.size(0), i0 = reached.lo[0];
      const float* d = data.data() + view.offset(i0, j, k);
      // What the fractions and labels take: the fraction after precedence under cell.
      const float* e = cell ? exclusive.data() + view.offset(i0, j, k) : d;
      T* o = out.as<T>() + out.offset(i0, j, k);
      if (intoOutput)
        for (std::int64_t i = 0; i < n; ++i) o[i] = std::max(o[i], quantizeAs<T>(d[i]));
      // Region-relative indices of the row's first voxel.
      const std::int64_t ri = i0 - region.lo[0], rj = j - region.lo[1], rk = k - region.lo[2];
      if (summary.fractions.byteSize() > 0) {
        const Grid& fg = summary.fractions.grid();
        T* f = summary.fractions.as<T>() + fg.linear(ri, rj, rk + std::int64_t(object) * nz);
        for (std::int64_t i = 0; i < n; ++i) f[i] = quantizeAs<T>(e[i]);
      }
      if (best.size() > 0) {
        float* b = bestFloats() + lg.linear(ri, rj, rk);
        // Under cell any fraction competes (the background's, at the slab's end).
        const float least = cell ? 0.0f : 0.5f;
        const auto label = [&](auto* l) {
          for (std::int64_t i = 0; i < n; ++i)
            if (e[i] >= least && e[i] > b[i]) {  // ties keep the lower index
              b[i] = e[i];
              l[i] = static_cast<std::remove_reference_t<decltype(*l)>>(object + 1);
            }
        };
        if (summary.labels.dtype() == DType::UInt8)
          label(summary.labels.as<std::uint8_t>() + lg.linear(ri, rj, rk));
        else
          label(summary.labels.as<std::uint16_t>() + lg.linear(ri, rj, rk));
      }
    });
  }
};

/// Under cell, after every object of the slab: label 0 (background) where
/// the background's fraction, background(slab offset), is at least the best
/// object's (a tie goes to the lower index, the background's 0).
template <class Background>
void finishCellLabels(ObjectScratch& s, VoxelizeSummary& summary, Background&& background) {
  if (s.best.size() == 0) return;
  const SlabView view{s.box, DType::Float32, nullptr};
  const Grid& lg = summary.labels.grid();
  const IndexBox& rg = s.region;
  ObjectScratch::forRows(s.box, [&](std::int64_t j, std::int64_t k) {
    const std::size_t lin = lg.linear(s.box.lo[0] - rg.lo[0], j - rg.lo[1], k - rg.lo[2]);
    const std::size_t at = view.offset(s.box.lo[0], j, k);
    for (std::int64_t i = 0; i < s.box.size(0); ++i) {
      if (background(at + std::size_t(i)) < double(s.bestFloats()[lin + i])) continue;
      if (summary.labels.dtype() == DType::UInt8)
        summary.labels.as<std::uint8_t>()[lin + i] = 0;
      else
        summary.labels.as<std::uint16_t>()[lin + i] = 0;
    }
  });
}

/// The labels and fractions volumes of `summary` for `objectCount` objects
/// over `region` (as options asks, each with `metadata`), and the scratch
/// they are merged from.
ObjectScratch makeObjectScratch(const Grid& grid, const IndexBox& region, std::size_t objectCount,
                                const VoxelizeOptions& options,
                                const std::map<std::string, std::string>& metadata,
                                VoxelizeSummary& summary);

}  // namespace vs::voxelize_detail
