#include "cell_precedence.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>

#include "cell_quadrature.h"

namespace vs::voxelize_detail {

CellPrecedence::CellPrecedence(std::vector<const CellWriter*> writers)
    : writers_(std::move(writers)) {}

void CellPrecedence::begin(const IndexBox& slab) {
  box_ = slab;
  covered_.assign(std::size_t(slab.voxelCount()), 0.0);
}

void CellPrecedence::exclusive(const IndexBox& reached, std::size_t o, const SlabView& own,
                               float* exclusive) {
  const CellWriter& w = *writers_[o];
  const Grid& g = w.frameGrid();
  const Vec3 h = g.spacing;
  const float* const f = reinterpret_cast<const float*>(own.data);
  const std::int64_t ny = reached.size(1), rows = ny * reached.size(2);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 4), [&](const auto& r) {
    std::vector<const Shape*> shapes;
    for (std::int64_t q = r.begin(); q != r.end(); ++q) {
      const std::int64_t j = reached.lo[1] + q % ny, k = reached.lo[2] + q / ny;
      const std::size_t at0 = own.offset(reached.lo[0], j, k);
      for (std::int64_t i = reached.lo[0]; i < reached.hi[0]; ++i) {
        const std::size_t at = at0 + std::size_t(i - reached.lo[0]);
        const double fo = f[at];
        double& v = covered_[at];
        double e = 0.0;
        if (fo <= 0.0 || v >= 1.0) {
          e = 0.0;
        } else if (v <= 0.0) {
          e = fo;
          v = fo;
        } else if (fo >= 1.0) {
          e = 1.0 - v;
          v = 1.0;
        } else {
          // Two objects share the cell: the union by quadrature, this object
          // first (its normal picks the lines), then the earlier ones there.
          shapes.assign(1, &w.frameShape());
          double tol = w.tolerance();
          for (std::size_t p = 0; p < o; ++p) {
            const IndexBox& rp = writers_[p]->reach();
            if (i < rp.lo[0] || i >= rp.hi[0] || j < rp.lo[1] || j >= rp.hi[1] || k < rp.lo[2] ||
                k >= rp.hi[2])
              continue;
            shapes.push_back(&writers_[p]->frameShape());
            tol = std::max(tol, writers_[p]->tolerance());
          }
          const Vec3 c = cellCentre(g, i, j, k);
          const double u = cellFraction(shapes, c - 0.5 * h, c + 0.5 * h, tol);
          const double vn = std::min(1.0, std::max({u, v, fo}));
          e = vn - v;
          v = vn;
        }
        exclusive[at] = static_cast<float>(e);
      }
    }
  });
}

}  // namespace vs::voxelize_detail
