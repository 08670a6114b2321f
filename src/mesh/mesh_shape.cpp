#include "volsample/mesh/mesh_shape.h"

#include <fmt/format.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <map>
#include <numeric>

#include "volsample/core/error.h"

namespace vs {

namespace {

using Tri = MeshShape::Tri;

using mesh_detail::HalfEdge;

// The half-edges ordered by (lo, hi, tri, k), in linear time: a stable
// counting sort by lo of the half-edges in (tri, k) order, then a stable
// sort by hi within each lo (insertion sort for a vertex's few edges).
std::vector<HalfEdge> halfEdges(const std::vector<Tri>& tris, std::size_t vertices) {
  std::vector<std::uint32_t> start(vertices + 1, 0);
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) ++start[std::min(t[k], t[(k + 1) % 3]) + 1];
  for (std::size_t v = 0; v < vertices; ++v) start[v + 1] += start[v];
  std::vector<HalfEdge> e(3 * tris.size());
  {
    std::vector<std::uint32_t> at(start.begin(), start.end() - 1);
    for (int t = 0; t < static_cast<int>(tris.size()); ++t)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = tris[t][k], b = tris[t][(k + 1) % 3];
        e[at[std::min(a, b)]++] = {std::min(a, b), std::max(a, b), t, k};
      }
  }
  for (std::size_t v = 0; v < vertices; ++v) {
    HalfEdge* const first = e.data() + start[v];
    HalfEdge* const last = e.data() + start[v + 1];
    if (last - first > 32) {  // a vertex of high valence: not quadratic
      std::stable_sort(first, last,
                       [](const HalfEdge& a, const HalfEdge& b) { return a.hi < b.hi; });
      continue;
    }
    for (HalfEdge* p = first + 1; p < last; ++p) {
      const HalfEdge x = *p;
      HalfEdge* q = p;
      for (; q > first && q[-1].hi > x.hi; --q) *q = q[-1];
      *q = x;
    }
  }
  return e;
}

// Calls f(first, last) for each group of half-edges on one undirected edge.
template <class F>
void forEachEdge(const std::vector<HalfEdge>& e, F&& f) {
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i + 1;
    while (j < e.size() && e[j].lo == e[i].lo && e[j].hi == e[i].hi) ++j;
    f(i, j);
    i = j;
  }
}

// The analysis' edge figures: boundary and non-manifold edges, boundary length.
void edgeFigures(const std::vector<HalfEdge>& e, const std::vector<Vec3>& v, MeshAnalysis& a) {
  a.boundaryEdges = a.nonManifoldEdges = 0;
  a.boundaryLength = 0.0;
  forEachEdge(e, [&](std::size_t i, std::size_t j) {
    if (j - i == 1) {
      ++a.boundaryEdges;
      a.boundaryLength += glm::length(v[e[i].lo] - v[e[i].hi]);
    }
    if (j - i > 2) ++a.nonManifoldEdges;
  });
}

Vec3 triNormal(const std::vector<Vec3>& v, const Tri& t) {
  return glm::cross(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]]);
}

// The corner of triangle b that is not on the edge (lo, hi).
std::uint32_t opposite(const Tri& b, std::uint32_t lo, std::uint32_t hi) {
  return b[0] != lo && b[0] != hi ? b[0] : b[1] != lo && b[1] != hi ? b[1] : b[2];
}

constexpr double kDeg = kPi / 180.0;

// Each triangle's winding number of the others at its centroid: the
// centroids in the tree's leaf order, so that a packet of them is close
// together (TriangleBvh::windings).
std::vector<double> centroidWindings(const TriangleBvh& tree, const std::vector<Vec3>& v,
                                     const std::vector<Tri>& tris) {
  std::vector<double> w(tris.size());
  const std::vector<int>& order = tree.leafOrder();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tris.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<Vec3> c(r.size());
                      std::vector<double> wind(r.size());
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const Tri& t = tris[order[i]];
                        c[i - r.begin()] = (v[t[0]] + v[t[1]] + v[t[2]]) / 3.0;
                      }
                      tree.windings(c.data(), order.data() + r.begin(), r.size(), wind.data());
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        w[order[i]] = wind[i - r.begin()];
                    });
  return w;
}

// Meshes above this many triangles give their temporaries back (malloc_trim).
constexpr std::size_t kTrimTriangles = 250'000;

}  // namespace

MeshShape::MeshShape(TriangleMesh mesh, MeshSolid mode, double thickness)
    : v_(std::move(mesh.vertices)), thickness_(thickness) {
  if (!(thickness >= 0.0) || !std::isfinite(thickness))
    throw Error(fmt::format("thickness must be >= 0 (got {})", thickness));
  std::vector<Tri> tris = std::move(mesh.triangles);
  if (tris.empty()) throw Error("the mesh has no triangles");
  orient(tris, analysis_, edges_);

  // Internal faces (nested or overlapping shells): only possible with several
  // pieces or non-manifold edges, so a clean single shell skips this pass.
  if (analysis_.components > 1 || analysis_.nonManifoldEdges > 0) {
    const std::vector<double> w = centroidWindings(TriangleBvh(v_, tris), v_, tris);
    std::vector<Tri> kept;
    for (std::size_t t = 0; t < tris.size(); ++t)
      if (w[t] >= 0.0 && w[t] < 1.0)
        kept.push_back(tris[t]);  // one side w - 1/2 < 1/2, the other w + 1/2 >= 1/2
    analysis_.internal = tris.size() - kept.size();
    if (kept.empty()) throw Error("every triangle is internal: the mesh bounds no solid");
    tris = std::move(kept);
    if (analysis_.internal > 0) {
      edges_ = halfEdges(tris, v_.size());
      edgeFigures(edges_, v_, analysis_);
    }
  }
  t_ = std::move(tris);
  for (const Tri& t : t_) {
    analysis_.area += 0.5 * glm::length(triNormal(v_, t));
    for (std::uint32_t i : t) bounds_.expand(v_[i]);
  }
  analysis_.closed = analysis_.boundaryEdges == 0 && analysis_.nonManifoldEdges == 0;

  // Auto: closed meshes are solid. An open one is solid when it still
  // encloses: the area-weighted mean of the winding number of the other
  // triangles at each centroid (the mean of its two sides' w) is 1/2 for a
  // closed surface, shrinks with the holes' solid angle, and is 0 for a flat
  // sheet; solid when it is at least 1/4.
  if (mode == MeshSolid::Auto && !analysis_.closed) {
    const std::vector<double> w = centroidWindings(bvh(), v_, t_);
    double sum = 0.0;
    for (std::size_t t = 0; t < t_.size(); ++t)  // in order: deterministic
      sum += w[t] * (0.5 * glm::length(triNormal(v_, t_[t])));
    analysis_.enclosure = sum / analysis_.area;
  }
  analysis_.solid = mode == MeshSolid::Solid ||
                    (mode == MeshSolid::Auto && (analysis_.closed || analysis_.enclosure >= 0.25));
#if defined(__GLIBC__)
  // A large mesh's temporary lists go back to the system now: glibc keeps
  // freed heap otherwise, and it would add to the peak next to the volume. A
  // small mesh's (under about 20 MB) stay for the next allocations, which
  // would otherwise fault their pages in afresh (a batch of small files).
  if (t_.size() > kTrimTriangles) malloc_trim(0);
#endif
}

void MeshShape::orient(std::vector<Tri>& tris, MeshAnalysis& a,
                       std::vector<HalfEdge>& edges) const {
  const int n = static_cast<int>(tris.size());
  edges = halfEdges(tris, v_.size());
  const std::vector<HalfEdge>& e = edges;
  edgeFigures(e, v_, a);  // the same edges after orientation (only corners' order changes)
  // Neighbours across manifold edges, and whether they run the edge the same
  // way (which consistent orientation forbids).
  std::vector<std::array<int, 3>> nb(n, {-1, -1, -1});
  std::vector<std::array<bool, 3>> same(n);
  forEachEdge(e, [&](std::size_t i, std::size_t j) {
    if (j - i != 2) return;
    const HalfEdge &x = e[i], &y = e[i + 1];
    const bool s = tris[x.tri][x.k] == tris[y.tri][y.k];
    nb[x.tri][x.k] = y.tri, same[x.tri][x.k] = s;
    nb[y.tri][y.k] = x.tri, same[y.tri][y.k] = s;
  });
  std::vector<signed char> flip(n, -1);
  std::vector<int> queue;
  for (int seed = 0; seed < n; ++seed) {
    if (flip[seed] >= 0) continue;
    ++a.components;
    queue.assign(1, seed);
    flip[seed] = 0;
    std::size_t flips = 0;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int t = queue[q];
      flips += flip[t];
      for (int k = 0; k < 3; ++k) {
        const int u = nb[t][k];
        if (u < 0 || flip[u] >= 0) continue;
        flip[u] = static_cast<signed char>(flip[t] ^ same[t][k]);
        queue.push_back(u);
      }
    }
    // The piece keeps the orientation most of its triangles had.
    if (2 * flips > queue.size())
      for (int t : queue) flip[t] ^= 1;
  }
  // An inside-out file: negative signed volume (about the centroid, which
  // makes it meaningful for open meshes too).
  Vec3 c(0.0);
  for (const Vec3& p : v_) c += p;
  c /= double(std::max<std::size_t>(1, v_.size()));
  double vol = 0.0;
  for (int t = 0; t < n; ++t) {
    const double s =
        glm::dot(v_[tris[t][0]] - c, glm::cross(v_[tris[t][1]] - c, v_[tris[t][2]] - c));
    vol += flip[t] ? -s : s;
  }
  for (int t = 0; t < n; ++t) {
    if (vol < 0.0) flip[t] ^= 1;
    if (flip[t]) {
      std::swap(tris[t][1], tris[t][2]);
      ++a.flipped;
    }
  }
  // The same half-edges for the oriented triangles: a flipped triangle's edge
  // k is its old edge 2 - k (corners 1 and 2 swapped), and the order, by
  // vertex pair and triangle, does not change.
  for (HalfEdge& h : edges)
    if (flip[h.tri]) h.k = 2 - h.k;
}

void MeshShape::buildBvh() const {
  std::lock_guard<std::mutex> lock(bvhLock_);
  if (bvhReady_.load(std::memory_order_relaxed)) return;
  // Isolated: a thread waiting inside the build must not pick up another
  // query of this mesh, which would wait for the lock it holds.
  tbb::this_task_arena::isolate([&] { bvh_ = TriangleBvh(v_, t_); });
  bvhReady_.store(true, std::memory_order_release);
}

void MeshShape::buildFeatures() const {
  std::lock_guard<std::mutex> lock(featuresLock_);
  if (featuresReady_.load(std::memory_order_relaxed)) return;
  tbb::this_task_arena::isolate([&] { buildFeatureTables(); });
  featuresReady_.store(true, std::memory_order_release);
}

// The triangles' unit normals (double), as both tables compute them.
std::vector<Vec3> MeshShape::faceNormals() const {
  std::vector<Vec3> faceN(t_.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, t_.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t t = r.begin(); t != r.end(); ++t)
                        faceN[t] = glm::normalize(triNormal(v_, t_[t]));
                    });
  return faceN;
}

void MeshShape::buildFeatureTables() const {
  const int n = static_cast<int>(t_.size());
  const std::vector<Vec3> faceN = faceNormals();  // double here; stored as float for signs
  // Each corner's angle (for the angle-weighted vertex normals).
  std::vector<std::array<double, 3>> cornerAngle(n);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 1024), [&](const tbb::blocked_range<int>& r) {
    for (int t = r.begin(); t != r.end(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t p = t_[t][k];
        const Vec3 u = v_[t_[t][(k + 1) % 3]] - v_[p], w = v_[t_[t][(k + 2) % 3]] - v_[p];
        cornerAngle[t][k] =
            std::acos(std::clamp(glm::dot(u, w) / (glm::length(u) * glm::length(w)), -1.0, 1.0));
      }
    }
  });
  const std::vector<HalfEdge> e = std::move(edges_);  // built with the orientation
  edges_ = {};
  triEdge_.assign(n, {-1, -1, -1});
  // Each undirected edge (a run of half-edges with one vertex pair) is an id,
  // in run order; the runs are found serially (one comparison per half-edge),
  // the edges' normals in parallel (each writes only its own slots).
  const std::vector<std::uint32_t> run = edgeRuns(e);
  const std::size_t edges = run.size() - 1;
  edgeN_.assign(edges, glm::vec3(0.0f));
  edgeOpen_.assign(edges, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, edges, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t id = r.begin(); id != r.end(); ++id) {
                        const std::size_t i = run[id], j = run[id + 1];
                        Vec3 sum(0.0);
                        for (std::size_t h = i; h < j; ++h) {
                          triEdge_[e[h].tri][e[h].k] = static_cast<int>(id);
                          sum += faceN[e[h].tri];
                        }
                        const bool open = j - i != 2;
                        edgeOpen_[id] = open;
                        if (!open) edgeN_[id] = glm::vec3(sum);
                      }
                    });
  vertOpen_.assign(v_.size(), 0);
  for (std::size_t id = 0; id < edges; ++id)
    if (edgeOpen_[id]) vertOpen_[e[run[id]].lo] = vertOpen_[e[run[id]].hi] = 1;

  // Angle-weighted vertex pseudo-normals.
  std::vector<Vec3> vertN(v_.size(), Vec3(0.0));
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) vertN[t_[t][k]] += cornerAngle[t][k] * faceN[t];
  vertN_.assign(vertN.begin(), vertN.end());
  faceN_.assign(faceN.begin(), faceN.end());
}

std::vector<std::uint32_t> MeshShape::edgeRuns(const std::vector<HalfEdge>& e) {
  std::vector<std::uint32_t> run;  // run[id], run[id + 1]: edge id's half-edges
  run.reserve(e.size() / 2 + 2);
  forEachEdge(e, [&](std::size_t i, std::size_t) { run.push_back(std::uint32_t(i)); });
  run.push_back(std::uint32_t(e.size()));
  return run;
}

void MeshShape::buildClasses() const {
  ensureFeatures();
  std::lock_guard<std::mutex> lock(classesLock_);
  if (classesReady_.load(std::memory_order_relaxed)) return;
  tbb::this_task_arena::isolate([&] { buildEntityClasses(); });
  classesReady_.store(true, std::memory_order_release);
}

// The paper model's entities: convex edges by dihedral angle, convex corners
// by solid angle. Only the paper model (and the models' plate check) asks for
// them, so the half-edges and face normals are built again here rather than
// kept beside every mesh.
void MeshShape::buildEntityClasses() const {
  classes_.clear();
  edgeClass_.assign(edgeN_.size(), -1);
  vertClass_.assign(v_.size(), -1);
  if (!analysis_.solid) {
    classes_.push_back({EntityKind::PlateFace, thickness_});
    return;
  }
  const int n = static_cast<int>(t_.size());
  const std::vector<Vec3> faceN = faceNormals();
  const std::vector<HalfEdge> e = halfEdges(t_, v_.size());  // the same order as the signs'
  const std::vector<std::uint32_t> run = edgeRuns(e);
  const std::size_t edges = run.size() - 1;
  std::vector<double> edgeAngle(edges), edgeBetween(edges);  // -1: no entity; the faces' angle
  // Interior dihedral angle of convex edges (the paper's edge entity); -1 for
  // open, flat (> 175 deg) and concave edges, which use the face table.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, edges, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t id = r.begin(); id != r.end(); ++id) {
                        const std::size_t i = run[id];
                        double angle = -1.0, between = 0.0;
                        if (!edgeOpen_[id]) {
                          const int t1 = e[i].tri, t2 = e[i + 1].tri;
                          const std::uint32_t o2 = opposite(t_[t2], e[i].lo, e[i].hi);
                          const bool convex = glm::dot(faceN[t1], v_[o2] - v_[e[i].lo]) < 0.0;
                          between =
                              std::acos(std::clamp(glm::dot(faceN[t1], faceN[t2]), -1.0, 1.0));
                          if (convex && kPi - between < 175 * kDeg) angle = kPi - between;
                        }
                        edgeAngle[id] = angle;
                        edgeBetween[id] = between;
                      }
                    });

  // Convex corners' solid angle.
  std::vector<double> angleSum(v_.size(), 0.0);
  std::vector<int> edgeCount(v_.size(), 0), concave(v_.size(), 0);
  for (std::size_t id = 0; id < edges; ++id) {
    // The edges again, in the same order, for the per-vertex angles.
    const std::size_t h = run[id];
    // Flat or concave: flat ones add pi, concave ones disqualify the corner.
    bool flatConvex = false;
    if (edgeAngle[id] < 0.0 && !edgeOpen_[id]) {
      const int t1 = e[h].tri, t2 = e[h + 1].tri;
      const std::uint32_t o2 = opposite(t_[t2], e[h].lo, e[h].hi);
      flatConvex = glm::dot(faceN[t1], v_[o2] - v_[e[h].lo]) <= 0.0;
    }
    for (std::uint32_t p : {e[h].lo, e[h].hi}) {
      ++edgeCount[p];
      if (edgeAngle[id] >= 0.0)
        angleSum[p] += edgeAngle[id];
      else if (!edgeOpen_[id]) {
        if (flatConvex)
          angleSum[p] += kPi - edgeBetween[id];
        else
          concave[p] = 1;
      }
    }
  }
  std::vector<double> vertApex(v_.size(), -1.0);
  // The faces at each vertex, in triangle order (for the box-corner test's
  // distinct face normals).
  std::vector<std::uint32_t> facesStart(v_.size() + 1, 0), faces(3 * std::size_t(n));
  for (const Tri& t : t_)
    for (std::uint32_t p : t) ++facesStart[p + 1];
  for (std::size_t p = 0; p < v_.size(); ++p) facesStart[p + 1] += facesStart[p];
  {
    std::vector<std::uint32_t> at(facesStart.begin(), facesStart.end() - 1);
    for (int t = 0; t < n; ++t)
      for (std::uint32_t p : t_[t]) faces[at[p]++] = std::uint32_t(t);
  }
  std::vector<Vec3> dirs;
  for (std::size_t p = 0; p < v_.size(); ++p) {
    if (vertOpen_[p] || concave[p] || edgeCount[p] < 3) continue;
    // Spherical polygon of the interior directions: area = sum of its angles
    // (the dihedral angles) - (m - 2) pi.
    const double omega = angleSum[p] - (edgeCount[p] - 2) * kPi;
    if (!(omega > 0.0 && omega < 2 * kPi)) continue;
    const double apex = std::acos(std::clamp(1.0 - omega / (2 * kPi), -1.0, 1.0));
    if (apex > 85 * kDeg) continue;  // nearly flat: the face table
    dirs.clear();
    for (std::uint32_t f = facesStart[p]; f < facesStart[p + 1]; ++f) {
      const int t = int(faces[f]);
      bool seen = false;
      for (const Vec3& d : dirs) seen = seen || glm::dot(d, faceN[t]) > 1.0 - 1e-9;
      if (!seen) dirs.push_back(faceN[t]);
    }
    const bool boxCorner = dirs.size() == 3 && std::abs(glm::dot(dirs[0], dirs[1])) < 1e-9 &&
                           std::abs(glm::dot(dirs[1], dirs[2])) < 1e-9 &&
                           std::abs(glm::dot(dirs[0], dirs[2])) < 1e-9;
    vertApex[p] = boxCorner ? 0.0 : apex;
  }

  // The classes.
  {
    classes_.push_back({EntityKind::SolidFace, 0.0});
    std::map<std::pair<int, long>, int> index;  // (kind, bin) -> class
    auto classFor = [&](EntityKind kind, double param, long bin) {
      auto [it, fresh] = index.try_emplace({int(kind), bin}, int(classes_.size()));
      if (fresh) classes_.push_back({kind, param});
      return it->second;
    };
    // Edge and corner entities in 5 degree bins (a smooth mesh has few tables).
    for (std::size_t id = 0; id < edgeClass_.size(); ++id) {
      const double a = edgeAngle[id];
      if (a < 0.0) continue;
      const long bin = std::lround(a / (5 * kDeg));
      edgeClass_[id] = bin == 18 ? classFor(EntityKind::SolidEdge, kPi / 2, 18)
                                 : classFor(EntityKind::SolidEdge, bin * 5 * kDeg, bin);
    }
    for (std::size_t v = 0; v < vertClass_.size(); ++v) {
      const double b = vertApex[v];
      if (b < 0.0) continue;
      const long bin = b == 0.0 ? -1 : std::max(1L, std::lround(b / (5 * kDeg)));
      vertClass_[v] = classFor(EntityKind::SolidVertex, bin < 0 ? 0.0 : bin * 5 * kDeg, bin);
    }
  }
}

Aabb MeshShape::bounds() const {
  return analysis_.solid ? bounds_ : bounds_.dilated(0.5 * thickness_);
}

bool MeshShape::inside(const Vec3& p, const TriangleBvh::Hit& h) const {
  ensureFeatures();
  Vec3 n;
  if (h.feature == 0) {
    n = Vec3(faceN_[h.triangle]);
  } else if (h.feature < 4) {
    const int e = triEdge_[h.triangle][h.feature - 1];
    if (edgeOpen_[e]) return winding(p) >= 0.5;
    n = Vec3(edgeN_[e]);
  } else {
    const std::uint32_t v = t_[h.triangle][h.feature - 4];
    if (vertOpen_[v]) return winding(p) >= 0.5;
    n = Vec3(vertN_[v]);
  }
  return glm::dot(p - h.point, n) <= 0.0;
}

EntityHit MeshShape::entityOf(const Vec3& p, const TriangleBvh::Hit& h) const {
  ensureClasses();
  const double d = std::sqrt(h.dist2);
  if (!analysis_.solid) return {0, d - 0.5 * thickness_};
  if (inside(p, h)) return {0, -d};
  int cls = -1;
  if (h.feature >= 1 && h.feature < 4) cls = edgeClass_[triEdge_[h.triangle][h.feature - 1]];
  if (h.feature >= 4) cls = vertClass_[t_[h.triangle][h.feature - 4]];
  return cls >= 0 ? EntityHit{cls, d} : EntityHit{0, d};
}

LocalShape MeshShape::localShape(const Vec3& p, double r) const {
  ensureFeatures();
  const TriangleBvh::Hit h = bvh().closest(p);
  const double d = std::sqrt(h.dist2);
  using K = LocalShape::Kind;
  const double reach = analysis_.solid ? r : r + 0.5 * thickness_;
  if (d >= reach) {
    if (!analysis_.solid) return {K::Outside};
    return {inside(p, h) ? K::Inside : K::Outside};
  }
  if (!analysis_.solid && d - 0.5 * thickness_ <= -r) return {K::Inside};
  // One plane, one orientation, no open edge among the triangles within reach.
  const Vec3 n = glm::normalize(triNormal(v_, t_[h.triangle]));
  const Vec3 a0 = v_[t_[h.triangle][0]];
  const double scale = std::max(1e-300, glm::length(bounds().hi - bounds().lo));
  bool plane = true;
  bvh().forEachNear(p, reach, [&](int t) {
    if (!plane) return;
    int f;
    const Tri& tr = t_[t];
    const Vec3 q = closestPointOnTriangle(p, v_[tr[0]], v_[tr[1]], v_[tr[2]], f);
    if (glm::dot(p - q, p - q) >= reach * reach) return;
    if (glm::dot(glm::normalize(triNormal(v_, tr)), n) < 1.0 - 1e-12 ||
        std::abs(glm::dot(v_[tr[0]] - a0, n)) > 1e-12 * scale)
      plane = false;
    for (int k = 0; k < 3; ++k) plane = plane && !edgeOpen_[triEdge_[t][k]];
  });
  if (!plane) return {K::Complex};
  const double z = glm::dot(p - a0, n);
  if (analysis_.solid) return {K::Plane, z};
  return {K::Slab, std::abs(z) - 0.5 * thickness_, thickness_};
}

void MeshShape::rayIntervals(const Vec3& origin, const Vec3& dir, double tmax,
                             IntervalList& out) const {
  out.clear();
  if (!analysis_.solid)
    throw Error(
        "the exact model does not integrate mesh shells (solid: false); use the "
        "distance, paper or point model");
  // Crossings (Moller-Trumbore), each marked entering (dir . n < 0) or leaving;
  // the state after a crossing is its kind, which makes the two hits of a ray
  // through a shared edge count once.
  std::vector<std::pair<double, bool>> hits;
  ensureFeatures();
  bvh().forEachOnSegment(origin, dir, tmax, [&](int t) {
    const Tri& tr = t_[t];
    const Vec3 e1 = v_[tr[1]] - v_[tr[0]], e2 = v_[tr[2]] - v_[tr[0]];
    const Vec3 pv = glm::cross(dir, e2);
    const double det = glm::dot(e1, pv);
    if (det == 0.0) return;
    const double inv = 1.0 / det;
    const Vec3 tv = origin - v_[tr[0]];
    const double u = glm::dot(tv, pv) * inv;
    if (u < 0.0 || u > 1.0) return;
    const Vec3 qv = glm::cross(tv, e1);
    const double w = glm::dot(dir, qv) * inv;
    if (w < 0.0 || u + w > 1.0) return;
    const double s = glm::dot(e2, qv) * inv;
    if (s > 0.0 && s <= tmax) hits.push_back({s, glm::dot(dir, Vec3(faceN_[t])) < 0.0});
  });
  std::sort(hits.begin(), hits.end());
  // The state at the origin: the first crossing tells it (leaving means the
  // ray started inside), which also holds for an origin on the surface; a ray
  // that crosses nothing is inside where its middle is.
  bool in;
  if (!hits.empty()) {
    in = !hits.front().second;
  } else {
    const Vec3 mid = origin + (0.5 * tmax) * dir;
    in = contains(mid);
  }
  double start = 0.0;
  for (const auto& [s, entering] : hits) {
    if (in && !entering) out.push_back({start, s});
    if (!in && entering) start = s;
    in = entering;
  }
  if (in && tmax > start) out.push_back({start, tmax});
}

bool MeshShape::boundaryTriangles(TriangleList& out) const {
  if (!analysis_.solid || !analysis_.closed) return false;
  out.reserve(out.size() + t_.size());
  for (const Tri& t : t_) out.push_back({v_[t[0]], v_[t[1]], v_[t[2]]});
  return true;
}

}  // namespace vs
