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
#include "volsample/voxelize/voxel_sink.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs::voxelize_detail {

// Labels and fractions (VoxelizeOptions): each object is written into a
// float scratch slab, then merged into the output (by maximum, quantized as
// the writers quantize, so its bytes do not change), its fractions and the
// labels. Merging costs about what writing the object costs.
struct ObjectScratch {
  IndexBox region;          // the outputs' voxels
  std::vector<float> best;  // labels: the largest density so far, per region voxel
  IndexBox box;             // the current slab
  std::vector<float> data;

  void begin(const IndexBox& slab) {
    box = slab;
    data.resize(std::size_t(slab.voxelCount()));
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
      T* o = out.as<T>() + out.offset(i0, j, k);
      if (intoOutput)
        for (std::int64_t i = 0; i < n; ++i) o[i] = std::max(o[i], quantizeAs<T>(d[i]));
      // Region-relative indices of the row's first voxel.
      const std::int64_t ri = i0 - region.lo[0], rj = j - region.lo[1], rk = k - region.lo[2];
      if (summary.fractions.byteSize() > 0) {
        const Grid& fg = summary.fractions.grid();
        T* f = summary.fractions.as<T>() + fg.linear(ri, rj, rk + std::int64_t(object) * nz);
        for (std::int64_t i = 0; i < n; ++i) f[i] = quantizeAs<T>(d[i]);
      }
      if (!best.empty()) {
        float* b = best.data() + lg.linear(ri, rj, rk);
        const auto label = [&](auto* l) {
          for (std::int64_t i = 0; i < n; ++i)
            if (d[i] >= 0.5f && d[i] > b[i]) {  // ties keep the lower index
              b[i] = d[i];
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

/// The labels and fractions volumes of `summary` for `objectCount` objects
/// over `region` (as options asks, each with `metadata`), and the scratch
/// they are merged from.
ObjectScratch makeObjectScratch(const Grid& grid, const IndexBox& region, std::size_t objectCount,
                                const VoxelizeOptions& options,
                                const std::map<std::string, std::string>& metadata,
                                VoxelizeSummary& summary);

}  // namespace vs::voxelize_detail
