// The geometric question every primitive answers.
//
// A Shape is a closed solid in world units. The voxelizer owns traversal and the
// density models own the filter; a shape only answers geometric queries:
//   - bounds():          a box containing the solid;
//   - signedDistance():  exact Euclidean signed distance (negative inside), or for
//                        composites a bound with |bound| <= |true distance| and the
//                        true sign, so a ball of radius |d| around p never crosses
//                        the surface (brick culling relies on this);
//   - nearestEntity():   which entity (face, edge, vertex, curved patch) is nearest,
//                        for the paper model's per-entity lookup tables (Fig. 3);
//   - localShape():      what the ball B(p, r) sees of the solid: nothing, all of it,
//                        one plane, a slab, a sphere, a tube, or something more
//                        complex; the exact model uses the matching Eq. 1 table and
//                        integrates numerically only for "complex";
//   - rayIntervals():    the parameter intervals where a ray is inside the solid
//                        (numerical integration of Eq. 1 along rays, CSG of sets).
//
// Thin primitives (disk, polygon) are solids too: plates of a given thickness
// (a disk is a flat cylinder, a polygon a prism), so every query is well defined.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "volsample/core/math.h"
#include "volsample/core/triangle_list.h"

namespace vs {

class ObjectWriter;  // object_writer.h
struct WriterContext;

/// The kinds of entity that have their own lookup table in the paper model.
enum class EntityKind {
  SolidFace,    // a planar face of a solid: half-space table
  SolidEdge,    // a straight (or nearly straight) edge of a solid; param = dihedral angle (rad)
  SolidVertex,  // a corner of a box (param = 0) or the apex of a cone (param = half-angle, rad)
  PlateFace,    // face of a plate; param = thickness (world units)
  PlateEdge,    // rim of a plate; param = thickness
  PlateVertex,  // corner of a polygon plate; param = thickness, param2 = interior angle (rad)
  Sphere,       // spherical surface; param = sphere radius
  Tube,         // cylindrical / tubular surface; param = tube radius
};

/// One class of entity a shape is made of, e.g. {SolidEdge, pi/2} for a box.
struct EntityClass {
  EntityKind kind = EntityKind::SolidFace;
  double param = 0.0;
  double param2 = 0.0;
  bool operator==(const EntityClass&) const = default;
};

/// The entity nearest to a point. `classIndex` indexes shape.entityClasses().
/// `distance` is the table argument in world units:
///   SolidFace/Sphere/Tube/PlateFace: signed distance to that surface (negative inside);
///   SolidEdge/SolidVertex:           distance to the edge line / vertex point (>= 0);
///   PlateEdge/PlateVertex:           distance to the mid-plane polygon's edge line /
///                                    vertex point (>= 0); inside the plate, where the
///                                    rim side is nearer than the faces, PlateEdge
///                                    carries the negative distance to that side.
struct EntityHit {
  int classIndex = 0;
  double distance = 0.0;
};

/// What a ball sees of a solid (see Shape::localShape).
struct LocalShape {
  enum class Kind {
    Outside,  // ball and solid disjoint
    Inside,   // ball inside the solid
    Plane,   // ball ∩ solid = ball ∩ half-space; a = signed distance of the centre to the plane
             // (negative inside)
    Slab,    // ball ∩ solid = ball ∩ {|z| <= b/2}; a = signed distance |z| - b/2, b = thickness
    Sphere,  // ball ∩ solid = ball ∩ sphere; a = distance to sphere centre, b = sphere radius
    Tube,    // ball ∩ solid = ball ∩ infinite cylinder; a = distance to axis, b = tube radius
    Wedge,   // ball ∩ solid = ball ∩ two perpendicular half-spaces (a box edge); a, b = signed
             // distances to the two planes (negative inside)
    Corner,  // ball ∩ solid = ball ∩ three mutually perpendicular half-spaces (a box corner);
             // a, b, c = signed distances to the three planes
    Complex,  // anything else: integrate Eq. 1 numerically
  };
  Kind kind = Kind::Complex;
  double a = 0.0;
  double b = 0.0;
  double c = 0.0;
};

/// Sorted, disjoint parameter intervals [t0, t1] along a ray.
struct Interval {
  double t0, t1;
};
using IntervalList = std::vector<Interval>;

class Shape {
 public:
  virtual ~Shape() = default;

  virtual Aabb bounds() const = 0;
  virtual double signedDistance(const Vec3& p) const = 0;
  /// Fills out[0..n) with signedDistance(p0 + step * i). Concrete shapes
  /// override it (through ShapeImpl) so the hot loop has no virtual call per voxel.
  virtual void signedDistanceRow(const Vec3& p0, const Vec3& step, int n, float* out) const;

  virtual std::vector<EntityClass> entityClasses() const = 0;
  virtual EntityHit nearestEntity(const Vec3& p) const = 0;
  virtual void nearestEntityRow(const Vec3& p0, const Vec3& step, int n, EntityHit* out) const;

  /// What the ball of radius r (world units) around p sees. Must be correct when
  /// it answers anything but Complex; Complex is always a safe answer.
  virtual LocalShape localShape(const Vec3& p, double r) const = 0;

  /// Appends to `out` (after clearing it) the sorted disjoint intervals of
  /// t in [0, tmax] where origin + t * dir (dir unit length) is inside the solid.
  virtual void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                            IntervalList& out) const = 0;

  /// Point-membership test (point sampling): signedDistance(p) <= 0.
  bool contains(const Vec3& p) const { return signedDistance(p) <= 0.0; }

  /// A faster way to voxelize this shape as a top-level object than the
  /// generic brick writer (object_writer.h), e.g. a mesh's narrow band, whose
  /// mode() says which pass of the voxelizer runs it; null (the default) when
  /// there is none for the context's model.
  virtual std::unique_ptr<ObjectWriter> fastWriter(const WriterContext& context) const;

  /// The `cell` filter's exact path (voxelize/cell_polyhedron.h): a
  /// polyhedral solid appends its boundary triangles, in world units,
  /// outward-oriented (a, b, c counter-clockwise seen from outside), and
  /// returns true; a curved or otherwise non-polyhedral solid returns false
  /// (the default) and its cell fractions come from quadrature.
  virtual bool boundaryTriangles(TriangleList& out) const;

  /// This solid moved rigidly, p -> rotation * p + translation (rotation
  /// orthonormal; a reflection is allowed), as a shape of its own kind, when
  /// it has one cheaper to evaluate than a TransformedShape around it
  /// (spheres and boxes keep their inlined kernels); null otherwise. Callers
  /// use movedShape(), which wraps the rest. The voxelizer moves objects into
  /// an oriented grid's own frame this way (voxelizer.h).
  virtual std::shared_ptr<const Shape> movedNatively(const Mat3& rotation,
                                                     const Vec3& translation) const;

  // Inlined kernels (shapes/inlined.h): a primitive the density models
  // evaluate in loops with no virtual call per row or voxel opts in from its
  // own header with the kernel members listed there and this override.

  /// How the paper model finds an inlined shape's nearest entities, a block of
  /// voxels at a time (the shape's static kEntityLanes).
  enum class EntityLanes {
    Distance,  // one entity class (0) at the signed distance: sdfLanes() in lanes
    Offsets,   // offsetsLanes() in lanes, then entityFromOffsets() per voxel
    Scalar,    // entity() per voxel
  };
  /// This shape's index in InlinedShapes (shapes/inlined.h); -1, the default,
  /// for a shape without an inlined kernel.
  virtual int inlinedKernel() const { return -1; }
};

/// CRTP helper: implements the row queries of Shape by inlining Derived's
/// non-virtual sdf(p) and entity(p).
template <class Derived>
class ShapeImpl : public Shape {
 public:
  double signedDistance(const Vec3& p) const override { return self().sdf(p); }
  void signedDistanceRow(const Vec3& p0, const Vec3& step, int n, float* out) const override {
    for (int i = 0; i < n; ++i) out[i] = static_cast<float>(self().sdf(p0 + step * double(i)));
  }
  EntityHit nearestEntity(const Vec3& p) const override { return self().entity(p); }
  void nearestEntityRow(const Vec3& p0, const Vec3& step, int n, EntityHit* out) const override {
    for (int i = 0; i < n; ++i) out[i] = self().entity(p0 + step * double(i));
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

using ShapePtr = std::shared_ptr<const Shape>;

/// `shape` moved rigidly (Shape::movedNatively, else a TransformedShape).
ShapePtr movedShape(const ShapePtr& shape, const Mat3& rotation, const Vec3& translation);

/// Boolean set operations (CsgShape) and fractional density operations (CSG nodes).
enum class CsgOp { Union, Intersection, Difference };

}  // namespace vs
