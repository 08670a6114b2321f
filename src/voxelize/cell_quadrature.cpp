#include "cell_quadrature.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "volsample/shapes/intervals.h"

namespace vs::voxelize_detail {

namespace {

// Gander and Gautschi's Gauss-Lobatto-Kronrod pair on [-1, 1] (adaptlob):
// the 4-point Lobatto rule (nodes ±1, ±1/√5) and its 7-point Kronrod
// extension (adds 0, ±√(2/3)). The nodes include the ends of every piece, so
// a feature that touches a cell's boundary, such as a sliver of the solid
// cutting off a corner of the cell, is seen by the first rule already; a
// purely interior rule (Gauss-Kronrod) can miss it between its outermost
// node and the end, whatever the tolerance.
const double kA = std::sqrt(2.0 / 3.0), kB = 1.0 / std::sqrt(5.0);
constexpr double kWk[4] = {11.0 / 210.0, 72.0 / 245.0, 125.0 / 294.0,
                           16.0 / 35.0};           // ±1, ±A, ±B, 0
constexpr double kWl[2] = {1.0 / 6.0, 5.0 / 6.0};  // ±1, ±B

struct Piece {
  double a, b, value, error;
};

// Pieces per adaptive integral: enough for a kink or a square-root edge to
// reach 1e-9 (each level halves the piece holding it), bounded so that a
// pathological integrand cannot run away.
constexpr int kMaxPieces = 160;
// The pieces each integral starts from. A line that misses a narrow part of
// the solid between two nodes reads 0 there, and no error estimate sees it:
// the inner integrals (along one line family) start finer, since where a
// plane of lines grazes the surface its chord in the other direction is
// narrow. (With 4 inner pieces a ball 1.4 cells across read 6.8e-7 off, a
// cone's apex cell 1e-6; 8 cost thick surfaces about 1.5x and meet 1e-7 on
// every ball radius measured, docs/PARTIAL_VOLUMES.md.)
constexpr int kInnerStart = 8, kOuterStart = 4;
static_assert(kInnerStart <= 8 && kOuterStart <= 8, "adaptive() keeps room for 8 starting pieces");

template <class F>
Piece lobattoKronrod(F& f, double a, double b) {
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  const double e = f(a) + f(b), fa = f(c - kA * h) + f(c + kA * h);
  const double fb = f(c - kB * h) + f(c + kB * h), f0 = f(c);
  const double k = kWk[0] * e + kWk[1] * fa + kWk[2] * fb + kWk[3] * f0;
  const double l = kWl[0] * e + kWl[1] * fb;
  return {a, b, k * h, std::abs((k - l) * h)};
}

// Breakpoints of an integrand inside (a, b), at most kMaxBreaks (sorted).
constexpr int kMaxBreaks = 24;
struct Breaks {
  std::array<double, kMaxBreaks> at;
  int n = 0;
  bool overflow = false;
  void add(double x) {
    if (n < kMaxBreaks)
      at[n++] = x;
    else
      overflow = true;
  }
};

// Globally adaptive: bisect the piece with the largest error estimate until
// their sum is at most tol. The first pieces are `start` equal ones, cut
// again at the integrand's known kinks (`breaks`), where a rule converges
// slowly and an estimate is unreliable. Deterministic (the pieces and the
// order they are summed in depend only on f and the breaks).
template <class F>
double adaptive(F&& f, double a, double b, double tol, int start, Breaks breaks = {}) {
  std::array<Piece, kMaxPieces> pieces;
  std::array<double, kMaxBreaks + 8> cuts;  // start <= 8
  int nCuts = 0;
  for (int p = 1; p < start; ++p) cuts[nCuts++] = a + (b - a) * p / start;
  if (!breaks.overflow)
    for (int k = 0; k < breaks.n; ++k)
      if (breaks.at[k] > a && breaks.at[k] < b) cuts[nCuts++] = breaks.at[k];
  std::sort(cuts.begin(), cuts.begin() + nCuts);
  int n = 0;
  double error = 0.0, prev = a;
  for (int k = 0; k <= nCuts; ++k) {
    const double next = k < nCuts ? cuts[k] : b;
    if (!(next > prev)) continue;  // a break at a cut, or two equal breaks
    pieces[n] = lobattoKronrod(f, prev, next);
    error += pieces[n++].error;
    prev = next;
  }
  while (error > tol && n + 1 <= kMaxPieces) {
    int worst = 0;
    for (int p = 1; p < n; ++p)
      if (pieces[p].error > pieces[worst].error) worst = p;
    const Piece w = pieces[worst];
    const double m = 0.5 * (w.a + w.b);
    if (!(m > w.a && m < w.b)) break;  // no more room in double
    pieces[worst] = lobattoKronrod(f, w.a, m);
    pieces[n++] = lobattoKronrod(f, m, w.b);
    error = 0.0;
    for (int p = 0; p < n; ++p) error += pieces[p].error;
  }
  double value = 0.0;
  for (int p = 0; p < n; ++p) value += pieces[p].value;
  return value;
}

}  // namespace

int cellLineAxis(const Shape& shape, const Vec3& centre, const Vec3& size) {
  int best = 0;
  double bestAbs = -1.0;
  for (int a = 0; a < 3; ++a) {
    Vec3 d(0.0);
    d[a] = 0.25 * size[a];
    const double g =
        std::abs(shape.signedDistance(centre + d) - shape.signedDistance(centre - d)) / size[a];
    if (g > bestAbs) {
      bestAbs = g;
      best = a;
    }
  }
  return best;
}

double cellFraction(std::span<const Shape* const> shapes, const Vec3& lo, const Vec3& hi,
                    double tol, int axis) {
  if (shapes.empty()) return 0.0;
  const Vec3 size = hi - lo;
  if (axis < 0) axis = cellLineAxis(*shapes[0], 0.5 * (lo + hi), size);
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;
  Vec3 dir(0.0);
  dir[axis] = 1.0;
  const double length = size[axis];
  thread_local IntervalList one, acc, merged;
  // The fraction of the line (u, v) (the cross-section in [0, 1]^2) inside.
  const auto line = [&](double u, double v) {
    Vec3 o = lo;
    o[b] = lo[b] + u * size[b];
    o[c] = lo[c] + v * size[c];
    shapes[0]->rayIntervals(o, dir, length, acc);
    for (std::size_t s = 1; s < shapes.size(); ++s) {
      shapes[s]->rayIntervals(o, dir, length, one);
      intervalUnion(acc, one, merged);
      std::swap(acc, merged);
    }
    clipIntervals(acc, 0.0, length);
    return std::clamp(intervalMeasure(acc) / length, 0.0, 1.0);
  };
  // |K7 - L4| is a reliable bound only once the pieces resolve the solid's
  // features: on coarse pieces a thin sliver of the cell (a cap cutting off
  // a corner) can lie between the nodes, and the estimate is then small by
  // chance. The rule is therefore asked for 1e-4 of the bound (measured
  // against an independent closed form, tests/cell_filter_test.cpp: at 1e-2
  // a sliver was missed by 3e-7), the inner integrals for a tenth of that:
  // the outer rule integrates their errors over a unit width.
  const double inner = 1e-5 * tol, outer = 9e-5 * tol;
  // Only over the part of the cross-section that the shapes' bounds cover:
  // a part much smaller than the cell would otherwise lie between the
  // starting nodes, where no estimate sees it (a ball of radius 0.05 cells
  // read up to 2e-5 low, one of 0.2 cells 4e-6; clipped, 2e-12 and 3e-9).
  // Where the bounds hold the cell, the domain is the whole cross-section.
  Aabb bounds;
  for (const Shape* shape : shapes) bounds.expand(shape->bounds());
  const auto unit = [&](double x, int a, double unbounded) {
    const double t = (x - lo[a]) / size[a];
    return std::isnan(t) ? unbounded : std::clamp(t, 0.0, 1.0);
  };
  const double u0 = unit(bounds.lo[b], b, 0.0), u1 = unit(bounds.hi[b], b, 1.0);
  const double v0 = unit(bounds.lo[c], c, 0.0), v1 = unit(bounds.hi[c], c, 1.0);
  if (!(u1 > u0 && v1 > v0)) return 0.0;  // no volume inside the cell
  // The kinks. The chord of line (u, v) is smooth in u while its ends stay
  // inside the cell; it kinks where an end meets the cell's face t = 0 or
  // t = length, that is where the surface crosses the lines (., v, 0) and
  // (., v, length). Their crossings, found by rays along b, split the inner
  // integral; the outer one is split where the surface crosses the four
  // edges along c at u0, u1 and t = 0, length. On smooth pieces the rule
  // converges at once, where the kinks had taken most of its pieces.
  // (Silhouettes, where lines graze the surface, and creases stay for the
  // refinement.)
  // The crossings, in unit coordinates of `along` (b or c) within [from, to],
  // of the two edge lines along it at the other cross-section coordinate
  // `across` and at t = 0 and t = length.
  thread_local IntervalList edge;
  const auto edgeCrossings = [&](int along, double across, double from, double to, Breaks& breaks) {
    const int other = along == b ? c : b;
    Vec3 d(0.0);
    d[along] = 1.0;
    const double tmax = (to - from) * size[along];
    for (const double t : {0.0, length}) {
      Vec3 o = lo;
      o[along] = lo[along] + from * size[along];
      o[other] = lo[other] + across * size[other];
      o[axis] = lo[axis] + t;
      for (const Shape* shape : shapes) {
        shape->rayIntervals(o, d, tmax, edge);
        for (const Interval& iv : edge)
          for (const double s : {iv.t0, iv.t1})
            if (s > 0.0 && s < tmax) breaks.add(from + s / size[along]);
      }
    }
  };
  Breaks outerBreaks;
  edgeCrossings(c, u0, v0, v1, outerBreaks);
  edgeCrossings(c, u1, v0, v1, outerBreaks);
  const double f = adaptive(
      [&](double v) {
        Breaks innerBreaks;
        edgeCrossings(b, v, u0, u1, innerBreaks);
        return adaptive([&](double u) { return line(u, v); }, u0, u1, inner, kInnerStart,
                        innerBreaks);
      },
      v0, v1, outer, kOuterStart, outerBreaks);
  return std::clamp(f, 0.0, 1.0);
}

}  // namespace vs::voxelize_detail
