#include "volsample/shapes/torus.h"

#include <fmt/format.h>

#include <algorithm>

#include "volsample/shapes/common.h"

namespace vs {

Torus::Torus(const Vec3& center, const Vec3& axis, double major, double minor)
    : center_(center), major_(major), minor_(minor) {
  detail::requireFinite(center, "center");
  axis_ = detail::requireDirection(axis, "axis");
  detail::requirePositive(major, "major radius");
  detail::requirePositive(minor, "minor radius");
  if (!(minor < major))
    throw Error(fmt::format(
        "torus minor radius must be smaller than the major radius (got {} >= {})", minor, major));
}

Aabb Torus::bounds() const {
  Aabb b = detail::diskBounds(center_, axis_, major_);
  return b.dilated(minor_);
}

std::vector<EntityClass> Torus::entityClasses() const { return {{EntityKind::Tube, minor_, 0.0}}; }

LocalShape Torus::localShape(const Vec3& p, double r) const {
  double d = sdf(p);
  if (d >= r) return {LocalShape::Kind::Outside};
  if (d <= -r) return {LocalShape::Kind::Inside};
  return {LocalShape::Kind::Complex};
}

namespace {

// Sorted roots of the monotone pieces of g on [lo, hi], where `breaks` are the
// sorted points in (lo, hi) that split it into pieces on which g is monotone.
template <class G, class DG>
void rootsOnPieces(const G& g, const DG& dg, double lo, double hi, const double* breaks, int nb,
                   double scale, double* roots, int& nr) {
  double a = lo, ga = g(lo);
  for (int i = 0; i <= nb; ++i) {
    double b = i < nb ? breaks[i] : hi;
    double gb = g(b);
    if (ga == 0.0) {
      if (nr == 0 || roots[nr - 1] != a) roots[nr++] = a;
    } else if ((ga < 0.0) != (gb < 0.0) && gb != 0.0) {
      roots[nr++] = detail::solveBracketed(g, dg, a, b, ga, scale);
    }
    a = b;
    ga = gb;
  }
  if (ga == 0.0 && (nr == 0 || roots[nr - 1] != a)) roots[nr++] = a;
}

}  // namespace

void Torus::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                         IntervalList& out) const {
  out.clear();
  // Parametrize by u = t - tc from the ray's closest approach to the centre, where
  // the quartic has no cubic term and all of the torus lies within |u| <= h.
  Vec3 w = origin - center_;
  double tc = -glm::dot(w, dir);
  Vec3 m = w + tc * dir;
  double m2 = glm::dot(m, m);
  double outer = major_ + minor_;
  double h2 = outer * outer - m2;
  if (h2 <= 0.0) return;
  double h = std::sqrt(h2);
  double lo = std::max(-h, -tc), hi = std::min(h, tmax - tc);
  if (!(hi > lo)) return;

  const double R2 = major_ * major_;
  double mz = glm::dot(m, axis_), dz = glm::dot(dir, axis_);
  double rhoM = std::sqrt(std::max(m2 - mz * mz, 0.0));
  double K = m2 + R2 - minor_ * minor_;
  // f(u) = (|x|^2 + R^2 - r^2)^2 - 4 R^2 rho^2 = u^4 + c2 u^2 + c1 u + c0, negative inside.
  double c2 = 2.0 * (m2 - R2 - minor_ * minor_) + 4.0 * R2 * dz * dz;
  double c1 = 8.0 * R2 * mz * dz;
  // c0 in factored form: it is the value at u = 0 and cancels badly otherwise.
  double c0 =
      ((rhoM - major_) * (rhoM - major_) + mz * mz - minor_ * minor_) * (K + 2.0 * major_ * rhoM);
  auto f = [&](double u) { return ((u * u + c2) * u + c1) * u + c0; };
  auto f1 = [&](double u) { return (4.0 * u * u + 2.0 * c2) * u + c1; };
  auto f2 = [&](double u) { return 12.0 * u * u + 2.0 * c2; };
  const double scale = outer;

  // Inflection points (roots of f'') split [lo, hi] into pieces where f' is monotone.
  double infl[2];
  int ni = 0;
  if (c2 < 0.0) {
    double q = std::sqrt(-c2 / 6.0);
    if (-q > lo && -q < hi) infl[ni++] = -q;
    if (q > lo && q < hi) infl[ni++] = q;
  }
  double crit[8];
  int nc = 0;
  rootsOnPieces(f1, f2, lo, hi, infl, ni, scale, crit, nc);
  // Critical points strictly inside (lo, hi) split it into pieces where f is monotone.
  double brk[8];
  int nbk = 0;
  for (int i = 0; i < nc; ++i)
    if (crit[i] > lo && crit[i] < hi && (nbk == 0 || crit[i] > brk[nbk - 1])) brk[nbk++] = crit[i];
  double roots[16];
  int nr = 0;
  rootsOnPieces(f, f1, lo, hi, brk, nbk, scale, roots, nr);

  // Classify the gaps between consecutive roots by the sign at their midpoints.
  double pts[20];
  int np = 0;
  pts[np++] = lo;
  for (int i = 0; i < nr; ++i)
    if (roots[i] > pts[np - 1] && roots[i] < hi) pts[np++] = roots[i];
  pts[np++] = hi;
  for (int i = 0; i + 1 < np; ++i) {
    double a = pts[i], b = pts[i + 1];
    if (f(0.5 * (a + b)) <= 0.0) {
      if (!out.empty() && out.back().t1 >= a + tc) {
        out.back().t1 = b + tc;
      } else {
        out.push_back({a + tc, b + tc});
      }
    }
  }
  for (Interval& iv : out) {
    iv.t0 = std::max(iv.t0, 0.0);
    iv.t1 = std::min(iv.t1, tmax);
  }
  std::erase_if(out, [](const Interval& iv) { return !(iv.t1 > iv.t0); });
}

ShapePtr Torus::movedNatively(const Mat3& rotation, const Vec3& translation) const {
  const auto p = [&](const Vec3& q) { return rotation * q + translation; };
  return std::make_shared<Torus>(p(center_), rotation * axis_, major_, minor_);
}

}  // namespace vs
