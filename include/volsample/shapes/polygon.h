// Polygon plate: a planar simple polygon (convex or concave) extruded to a prism
// of height `thickness` centred on its plane. thickness 0 is allowed as for Disk:
// no ray intervals, and sdf is the distance to the flat polygon.
#pragma once

#include <limits>
#include <vector>

#include "volsample/shapes/common.h"
#include "volsample/shapes/shape.h"

namespace vs {

class Polygon final : public ShapeImpl<Polygon> {
 public:
  /// Throws vs::Error for fewer than 3 distinct vertices, repeated consecutive
  /// vertices (the first must not be repeated at the end), collinear or
  /// non-coplanar vertices (tolerance 1e-6 of the polygon's size), a
  /// self-intersecting outline, a negative thickness or non-finite input.
  Polygon(const std::vector<Vec3>& vertices, double thickness);

  const Vec3& origin() const { return origin_; }
  const Vec3& normal() const { return normal_; }  // the outline is counter-clockwise about it
  double thickness() const { return thickness_; }
  /// Vertices in the plane frame (origin, uAxis, vAxis), counter-clockwise.
  const std::vector<Vec2>& vertices2d() const { return verts_; }
  /// Interior angle at each vertex (rad, > pi at reflex vertices).
  const std::vector<double>& interiorAngles() const { return angles_; }

  Vec2 project(const Vec3& p, double& z) const {
    Vec3 w = p - origin_;
    z = glm::dot(w, normal_);
    return {glm::dot(w, uAxis_), glm::dot(w, vAxis_)};
  }

  double sdf(const Vec3& p) const {
    double z;
    Near n = nearest(project(p, z));
    return detail::cappedSdf(n.signedDist(), std::abs(z) - 0.5 * thickness_);
  }
  /// Classes: 0 {PlateFace, t}, 1 {PlateEdge, t}, then {PlateVertex, t, angle}
  /// for each distinct interior angle. Projection inside: face, |z| - t/2;
  /// outside: the nearest edge interior or vertex, with the 3D distance to it.
  EntityHit entity(const Vec3& p) const {
    double z;
    Near n = nearest(project(p, z));
    // Inside the plate and nearer a side than the faces: that edge, at minus the
    // in-plane distance (vertices inside are rare enough to share the edge table).
    if (n.inside && n.dist2 < std::pow(std::max(0.0, 0.5 * thickness_ - std::abs(z)), 2))
      return {1, -std::sqrt(n.dist2)};
    if (n.inside) return {0, std::abs(z) - 0.5 * thickness_};
    double d = std::sqrt(n.dist2 + z * z);
    if (n.t > 0.0 && n.t < 1.0) return {1, d};
    size_t k = n.t <= 0.0 ? n.edge : (n.edge + 1 == angles_.size() ? 0 : n.edge + 1);
    return {vertexClass_[k], d};
  }

  /// Signed 2D distance to the outline (negative inside).
  double signedDistance2d(const Vec2& q) const { return nearest(q).signedDist(); }
  bool inside2d(const Vec2& q) const;

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override { return classes_; }
  /// Outside / Inside; Slab{|z| - t/2, t} when the projection is inside with 2D
  /// distance >= r to the outline; else Complex.
  LocalShape localShape(const Vec3& p, double r) const override;
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;
  /// The prism's triangles, outward: the outline ear-clipped (concave
  /// outlines too) for the two caps, two triangles per side. Thickness 0 is a
  /// solid of no volume: true with no triangles (its cell fractions are 0).
  bool boundaryTriangles(TriangleList& out) const override;
  /// The outline's triangles (indices into vertices2d()), counter-clockwise.
  std::vector<std::array<std::size_t, 3>> triangulate2d() const;

 private:
  struct Near {
    double dist2;  // squared 2D distance to the outline
    size_t edge;   // nearest edge (from vertex edge to edge + 1)
    double t;      // foot position on it, 0..1
    bool inside;
    double signedDist() const { return inside ? -std::sqrt(dist2) : std::sqrt(dist2); }
  };
  Near nearest(const Vec2& q) const {
    Near n{std::numeric_limits<double>::infinity(), 0, 0.0, false};
    const size_t count = angles_.size();
    for (size_t i = 0; i < count; ++i) {
      const Vec2& a = verts_[i];
      const Vec2& e = edges_[i];
      Vec2 w = q - a;
      double t = std::clamp(glm::dot(w, e) * invLen2_[i], 0.0, 1.0);
      Vec2 dv = w - t * e;
      double d2 = glm::dot(dv, dv);
      if (d2 < n.dist2) n = {d2, i, t, n.inside};
      // Crossing number with the half-open rule along +x.
      const Vec2& b = verts_[i + 1];
      if ((a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) * e.x / e.y) n.inside = !n.inside;
    }
    return n;
  }

  Vec3 origin_, normal_, uAxis_, vAxis_;
  double thickness_;
  std::vector<Vec2> verts_;  // counter-clockwise, with the first repeated at the end
  std::vector<Vec2> edges_;  // verts_[i + 1] - verts_[i]
  std::vector<double> invLen2_;
  std::vector<double> angles_;  // interior angle per vertex
  std::vector<int> vertexClass_;
  std::vector<EntityClass> classes_;
  std::vector<Vec3> corners_;  // world positions of the vertices on the mid-plane
};

}  // namespace vs
