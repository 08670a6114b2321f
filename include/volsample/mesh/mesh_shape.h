// A triangle mesh as a Shape: exact unsigned distance through a BVH, with a
// sign that survives imperfect meshes (docs/MESHES.md).
//
// On construction the mesh is analysed once:
//   1. orientation: triangles are made consistent across manifold edges by a
//      breadth-first walk, each connected piece keeps the orientation most of
//      its triangles had, and the whole mesh is flipped if its signed volume
//      is negative (so flipped triangles and inside-out files are repaired);
//   2. internal faces: when the mesh has several pieces or non-manifold edges
//      (nested or overlapping shells), a triangle whose two sides both have
//      generalized winding number >= 1/2 (or both < 1/2) bounds nothing and is
//      dropped (w is evaluated at its centroid without the triangle itself,
//      the two sides being w_others -/+ 1/2; Jacobson et al. 2013);
//   3. pseudo-normals: angle-weighted at vertices, summed at edges
//      (Baerentzen & Aanaes 2005), and each edge's dihedral angle.
// Steps 1 and 2 and the analysis' figures run in the constructor; the BVH
// and step 3's tables (what distances, signs, entities and rays read) are
// built on the first query that needs them, once, so the cell filter's exact
// path (boundaryTriangles) never pays for them. Queries are thread-safe.
// sign(p): the side of the closest feature's pseudo-normal, exact for closed
// manifold meshes; where the closest feature touches an open (boundary or
// non-manifold) edge, the generalized winding number decides instead,
// w(p) >= 1/2 meaning inside (fast winding numbers, Barill et al. 2018).
//
// A mesh that is not solid is a shell: the points within thickness/2 of the
// surface (sdf = unsigned distance - thickness/2), like the disk and polygon
// plates.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "volsample/mesh/mesh.h"
#include "volsample/mesh/triangle_bvh.h"
#include "volsample/shapes/shape.h"

namespace vs {

enum class MeshSolid { Auto, Solid, Shell };

namespace mesh_detail {
// One corner-to-corner edge of a triangle, keyed by its unordered vertex pair.
struct HalfEdge {
  std::uint32_t lo, hi;
  int tri, k;  // edge k of tri: corner k -> corner k + 1
};
}  // namespace mesh_detail

struct MeshAnalysis {
  std::size_t components = 0;
  std::size_t flipped = 0;           // triangles whose orientation was reversed
  std::size_t internal = 0;          // triangles dropped as bounding nothing
  std::size_t boundaryEdges = 0;     // edges with one triangle
  std::size_t nonManifoldEdges = 0;  // edges with three or more
  double area = 0.0, boundaryLength = 0.0;
  /// Open meshes under Auto: area-weighted mean winding number of the other
  /// triangles at each centroid (1/2 closed, 0 a flat sheet); 0.5 when closed.
  double enclosure = 0.5;
  bool closed = false;  // no boundary or non-manifold edge among the kept triangles
  bool solid = true;    // the decision for MeshSolid::Auto (or the requested mode)
};

class MeshShape final : public ShapeImpl<MeshShape> {
 public:
  /// `thickness` (world units) is the shell's; it is ignored for solids.
  /// Auto: closed meshes are solid; open ones are solid when they still
  /// enclose (MeshAnalysis::enclosure >= 1/4), else shells.
  MeshShape(TriangleMesh mesh, MeshSolid mode, double thickness);
  MeshShape(const MeshShape&) = delete;  // the BVH points into the vertex and triangle lists
  MeshShape& operator=(const MeshShape&) = delete;

  double sdf(const Vec3& p) const {
    const TriangleBvh::Hit h = bvh().closest(p);
    const double d = std::sqrt(h.dist2);
    if (!analysis_.solid) return d - 0.5 * thickness_;
    return inside(p, h) ? -d : d;
  }
  /// Solid: 0 {SolidFace} with the signed distance; outside a convex edge or
  /// corner, that edge's {SolidEdge, dihedral angle (5 degree bins)} or the
  /// corner's class ({SolidVertex, 0}, the box corner, for three perpendicular
  /// faces; else the cone apex of the same solid angle) with the distance to
  /// it. Shell: 0 {PlateFace, thickness} with unsigned distance - thickness/2.
  EntityHit entity(const Vec3& p) const { return entityOf(p, bvh().closest(p)); }

  Aabb bounds() const override;
  std::vector<EntityClass> entityClasses() const override {
    ensureClasses();
    return classes_;
  }
  /// Outside / Inside when the ball does not reach the surface; Plane when
  /// every triangle the ball meets lies in one plane with one orientation and
  /// no open edge (shell: Slab); else Complex.
  LocalShape localShape(const Vec3& p, double r) const override;
  /// Crossings of the ray with the triangles (Moller-Trumbore); after each the
  /// ray is inside when it entered (against the normal). The state at the
  /// origin is the opposite of the first crossing's, or, with no crossing, the
  /// sign at the segment's middle (so an origin on the surface works).
  void rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                    IntervalList& out) const override;
  /// The narrow-band writer (mesh_voxelizer.h) under the distance, paper and
  /// point models; null under exact (the generic writer integrates Eq. 1).
  std::unique_ptr<ObjectWriter> fastWriter(const WriterContext& context) const override;
  /// The kept, oriented triangles when the mesh is a closed solid (the cell
  /// filter's exact path); false for a shell or an open mesh, whose
  /// inside-ness is the winding number's and not a polyhedron's.
  bool boundaryTriangles(TriangleList& out) const override;

  /// Builds the sign tables now rather than on the first query (and with
  /// `entities`, the paper model's entity classes too); bvh() builds the BVH.
  void prepareFeatures(bool entities = false) const {
    ensureFeatures();
    if (entities) ensureClasses();
  }

  // For the narrow-band voxelizer (mesh_voxelizer.cpp) and tests.
  using Tri = TriangleBvh::Tri;
  const std::vector<Vec3>& vertices() const { return v_; }
  const std::vector<Tri>& triangles() const { return t_; }  // kept and oriented
  const TriangleBvh& bvh() const {
    if (!bvhReady_.load(std::memory_order_acquire)) buildBvh();
    return bvh_;
  }
  const MeshAnalysis& analysis() const { return analysis_; }
  bool solid() const { return analysis_.solid; }
  double thickness() const { return thickness_; }
  /// Inside test given the closest hit of p (see the header comment).
  bool inside(const Vec3& p, const TriangleBvh::Hit& h) const;
  EntityHit entityOf(const Vec3& p, const TriangleBvh::Hit& h) const;
  /// Generalized winding number at p.
  double winding(const Vec3& p) const { return bvh().winding(p); }

 private:
  using HalfEdge = mesh_detail::HalfEdge;
  void orient(std::vector<Tri>& tris, MeshAnalysis& a, std::vector<HalfEdge>& edges) const;
  void ensureFeatures() const {
    if (!featuresReady_.load(std::memory_order_acquire)) buildFeatures();
  }
  void ensureClasses() const {
    if (!classesReady_.load(std::memory_order_acquire)) buildClasses();
  }
  void buildBvh() const;       // once (bvh_)
  void buildFeatures() const;  // once (the sign tables below)
  void buildClasses() const;   // once (edgeClass_, vertClass_, classes_), after the features
  void buildFeatureTables() const;
  void buildEntityClasses() const;
  std::vector<Vec3> faceNormals() const;
  static std::vector<std::uint32_t> edgeRuns(const std::vector<HalfEdge>& e);

  std::vector<Vec3> v_;
  std::vector<Tri> t_;
  double thickness_;
  MeshAnalysis analysis_;
  Aabb bounds_;  // of the kept triangles
  // Built on first use (mutable: a query builds them, under their locks).
  mutable std::mutex bvhLock_, featuresLock_, classesLock_;
  mutable std::atomic<bool> bvhReady_{false}, featuresReady_{false}, classesReady_{false};
  mutable TriangleBvh bvh_;
  mutable std::vector<HalfEdge> edges_;   // of t_, in edge order, until the features are built
  mutable std::vector<glm::vec3> faceN_;  // unit normals (the sign's; planes use doubles)
  mutable std::vector<std::array<int, 3>> triEdge_;  // edge id of corner k -> k+1
  mutable std::vector<glm::vec3> edgeN_, vertN_;     // pseudo-normals (zero where open), signs only
  mutable std::vector<unsigned char> edgeOpen_, vertOpen_;
  mutable std::vector<int> edgeClass_, vertClass_;  // paper classes, -1 = face table
  mutable std::vector<EntityClass> classes_;
};

}  // namespace vs
