// The primitives whose densities the models evaluate in inlined loops, with no
// virtual call per row or voxel: the commonest leaves of big scenes. The
// density models are templates over a shape's kernel members and never name a
// shape; this list is the one place that does. A shape opts in from its own
// header with
//   template <class D> D sdfLanes(const D& x, const D& y, const D& z) const;
//       sdf() for D = double or a SIMD pack of doubles (models' lanes), the
//       same operations in the same order, so every lane equals sdf();
//   EntityHit entity(const Vec3& p) const;
//   static constexpr EntityLanes kEntityLanes;  how the paper model finds its
//       entities a block at a time (Shape::EntityLanes; Offsets also needs
//       offsetsLanes() and a static entityFromOffsets(), as Box has);
//   RoundSolid roundSolid() const;  only for a sphere or a capsule of some
//       segment: its rows' reach and fill (models/row_spans.h);
//   int inlinedKernel() const override { return inlinedIndex<Self>(); }
// and its entry in InlinedShapes below.
#pragma once

#include <type_traits>
#include <utility>

#include "volsample/shapes/box.h"
#include "volsample/shapes/capsule.h"
#include "volsample/shapes/round_solid.h"
#include "volsample/shapes/sphere.h"

namespace vs {

template <class... S>
struct ShapeList {};

/// Every shape with an inlined kernel; Shape::inlinedKernel() is the index here.
using InlinedShapes = ShapeList<Sphere, Box, Capsule>;

namespace detail {
template <class T, class... S>
constexpr int indexIn(ShapeList<S...>) {
  int i = 0, found = -1;
  ((std::is_same_v<T, S> ? (found = i, ++i) : ++i), ...);
  return found;
}
}  // namespace detail

/// S's index in InlinedShapes (-1 when it has none).
template <class S>
constexpr int inlinedIndex() {
  return detail::indexIn<S>(InlinedShapes{});
}

/// Whether the inlined shape S is round (a sphere or a capsule: roundSolid()).
template <class S>
constexpr bool isRound = requires(const S& s) {
  s.roundSolid();
};

/// Calls f(static_cast<const S&>(shape)) for the inlined shape type S that
/// shape.inlinedKernel() names; false (no call) for a shape without one.
template <class F>
bool visitInlined(const Shape& shape, F&& f) {
  const int index = shape.inlinedKernel();
  return [&]<class... S>(ShapeList<S...>) {
    int i = 0;
    return ((index == i++ ? (f(static_cast<const S&>(shape)), true) : false) || ...);
  }(InlinedShapes{});
}

}  // namespace vs
