// Labels and fractions under the `cell` filter (docs/PARTIAL_VOLUMES.md,
// "Labels"): where objects overlap, earlier objects take precedence, so
// object o's fraction of a cell is |cell ∩ O_o \ (O_0 ∪ ... ∪ O_{o-1})| and
// the objects' fractions plus the background's (1 - |cell ∩ ∪ O|) sum to 1.
// Internal to src/voxelize.
//
// Contract. Per slab, `covered` holds V = |cell ∩ (O_0 ∪ ... ∪ O_{o-1})| of
// each cell after the objects before o. exclusive() turns object o's own
// fractions f (the writer's, in the scratch slab) into e = V' - V, with V'
// the new union: V' = V where f = 0, f where V = 0, 1 where f = 1 or V = 1
// (no geometry needed; exact wherever f is), and otherwise (two objects
// share the cell fractionally) the quadrature of the union of o and the
// earlier objects whose reach holds the cell (cell_quadrature.h, within the
// largest of their tolerances), kept at least max(V, f). So Σ e = V_n
// telescopes, every e is in [0, 1], and the result depends only on the
// objects and the cell's global index.
#pragma once

#include <cstddef>
#include <vector>

#include "cell_writer.h"
#include "volsample/voxelize/voxel_sink.h"

namespace vs::voxelize_detail {

class CellPrecedence {
 public:
  /// The objects' cell writers, in object order (all on the same grid).
  explicit CellPrecedence(std::vector<const CellWriter*> writers);

  /// A new slab: nothing covered yet.
  void begin(const IndexBox& slab);
  /// own: the scratch slab (float, over the slab) with object o's fractions
  /// over `reached`; writes e into `exclusive` (same layout) there and
  /// updates the covered fractions.
  void exclusive(const IndexBox& reached, std::size_t o, const SlabView& own, float* exclusive);
  /// 1 - V of a slab voxel after every object: the background's fraction.
  double background(std::size_t slabOffset) const { return 1.0 - covered_[slabOffset]; }

 private:
  std::vector<const CellWriter*> writers_;
  IndexBox box_;
  std::vector<double> covered_;
};

}  // namespace vs::voxelize_detail
