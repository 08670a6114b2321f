#include "volsample/mesh/mesh_voxelizer.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>

#include "band_scatter.h"

namespace vs {

namespace {

using mesh_detail::BandPass;
using mesh_detail::ceilIndex;
using mesh_detail::floorIndex;
using mesh_detail::kChunk;
using mesh_detail::kGroup;
using mesh_detail::SliceBuffers;

// The most triangle setups a thread keeps for one bin of slices (about 24 MB).
constexpr std::uint32_t kMaxCachedSetups = 1u << 17;

// Steps 3 and 4 for row j of slice k, over the reach's x range. line[i - lx]
// is the output voxel (i, j, k). `prevSide` is the side (1 inside) of voxel
// (X0, j - 1, k) when that row was just done (else -1); the function returns
// the side of voxel (X0, j, k) for the next row.
template <class T, NarrowBandRule Rule>
int finishRow(const BandPass& P, std::int64_t j, std::int64_t k, SliceBuffers& buf, T* line,
              std::int64_t lx, int prevSide, std::uint64_t& band, std::uint64_t& interior) {
  const MeshShape& mesh = *P.mesh;
  const std::int64_t X0 = P.reach.lo[0], X1 = P.reach.hi[0], W = X1 - X0;
  const bool solid = mesh.solid();
  const float rb2 = P.rb * P.rb;
  const float inv = static_cast<float>(1.0 / P.u);
  const double invU = 1.0 / P.u;
  const double half = 0.5 * mesh.thickness();
  const auto& V = mesh.vertices();
  const auto& Tr = mesh.triangles();
  buf.bandX.clear();
  buf.bandIn.clear();
  const std::int64_t row = j - P.reach.lo[1];
  float* const rowD = buf.d2.data() + row * W;  // rowD[i - X0]: voxel i
  const int* const rowT = buf.tri.data() + row * W;
  const Vec3 p0 = P.g.worldFromIndex(0, j, k);
  const bool oriented = !P.g.axisAligned();
  auto world = [&](std::int64_t i) {  // worldFromIndex(i, j, k)
    if (oriented) return P.g.worldFromIndex(i, j, k);
    return Vec3(P.g.origin.x + P.g.spacing.x * double(i), p0.y, p0.z);
  };
  // The touched chunks in increasing x (so band voxels come in order), each
  // reset for the next slice once read.
  std::uint64_t* const rowBits = buf.touched.data() + std::size_t(row) * buf.words;
  auto bandVoxel = [&](std::int64_t i) {
    const Vec3 p = world(i);
    const auto& t = Tr[rowT[i - X0]];
    TriangleBvh::Hit h;
    h.triangle = rowT[i - X0];
    h.point = closestPointOnTriangle(p, V[t[0]], V[t[1]], V[t[2]], h.feature);
    h.dist2 = glm::dot(p - h.point, p - h.point);
    const double d = std::sqrt(h.dist2);
    bool in = false;
    double sd;
    if (solid) {
      in = mesh.inside(p, h);
      sd = in ? -d : d;
    } else {
      sd = d - half;
    }
    float v = 0.0f;
    // The model's rule, fixed per pass (a template argument), so the band
    // loop has no branch on it.
    if constexpr (Rule == NarrowBandRule::HalfSpaceProfile) {
      v = (*P.H)(static_cast<float>(sd) * inv);
    } else if constexpr (Rule == NarrowBandRule::Step) {
      v = static_cast<float>(sd) <= 0.0f ? 1.0f : 0.0f;
    } else if constexpr (Rule == NarrowBandRule::EntityTables) {
      const EntityHit e = mesh.entityOf(p, h);
      v = (*P.entity)[e.classIndex](e.distance * invU);
    }
    T& out = line[i - lx];
    out = std::max(out, quantizeAs<T>(v));
    buf.bandX.push_back(int(i));
    buf.bandIn.push_back(in);
  };
  for (std::size_t w = 0; w < buf.words; ++w) {
    for (std::uint64_t bits = rowBits[w]; bits != 0; bits &= bits - 1) {
      const std::int64_t c = std::int64_t(w * 64) + std::countr_zero(bits);
      const std::int64_t a = X0 + c * kChunk, b = std::min(X1, a + kChunk);
      for (std::int64_t i = a; i < b; ++i)
        if (rowD[i - X0] < rb2) bandVoxel(i);
      std::fill(rowD + (a - X0), rowD + (b - X0), std::numeric_limits<float>::infinity());
    }
    rowBits[w] = 0;
  }
  band += buf.bandX.size();
  if (!solid) return 0;

  // 4. Interior fill between band voxels. A non-band voxel is farther than the
  // band radius (> one voxel spacing) from the surface, so no surface passes
  // between it and a neighbour (along the row, or in the next row): it has
  // the side of its neighbours. An end of the reach takes the side of the
  // band voxel next to it, or outside when it lies outside the mesh's bounds;
  // this depends on the voxels alone, not on where the region clips the row,
  // so a region is the block of the whole grid's result.
  auto outsideBox = [&](const Vec3& p) {
    return p.x < P.box.lo.x || p.x > P.box.hi.x || p.y < P.box.lo.y || p.y > P.box.hi.y ||
           p.z < P.box.lo.z || p.z > P.box.hi.z;
  };
  auto endSide = [&](std::int64_t endVoxel, int neighbourSide) -> int {
    return outsideBox(world(endVoxel)) ? 0 : neighbourSide;
  };
  auto fill = [&](std::int64_t a, std::int64_t b) {
    std::fill(line + (a - lx), line + (b - lx), fullDensityAs<T>());
    interior += static_cast<std::uint64_t>(b - a);
  };
  // Where the sides disagree (a row through a hole): the winding number per voxel.
  auto perVoxel = [&](std::int64_t a, std::int64_t b) {
    for (std::int64_t i = a; i < b; ++i)
      if (mesh.winding(world(i)) >= 0.5) {
        line[i - lx] = fullDensityAs<T>();
        ++interior;
      }
  };
  auto run = [&](std::int64_t a, std::int64_t b, int left, int right) {
    if (a >= b) return;
    if (left == right) {
      if (left == 1) fill(a, b);
    } else {
      perVoxel(a, b);
    }
  };
  const std::size_t nb = buf.bandX.size();
  if (nb == 0) {
    // No surface crosses the row: one side for all of it, that of an end
    // outside the bounds, else of the row before, else a winding number.
    int side;
    if (outsideBox(world(X0)) || outsideBox(world(X1 - 1)))
      side = 0;
    else if (prevSide >= 0)
      side = prevSide;
    else
      side = mesh.winding(world((X0 + X1) / 2)) >= 0.5;
    if (side == 1) fill(X0, X1);
    return side;
  }
  const std::int64_t first = buf.bandX.front(), last = buf.bandX.back();
  const int leftSide = endSide(X0, buf.bandIn.front());
  run(X0, first, leftSide, buf.bandIn.front());
  for (std::size_t m = 0; m + 1 < nb; ++m)
    run(buf.bandX[m] + 1, buf.bandX[m + 1], buf.bandIn[m], buf.bandIn[m + 1]);
  run(last + 1, X1, buf.bandIn.back(), endSide(X1 - 1, buf.bandIn.back()));
  if (first == X0) return buf.bandIn.front();
  if (leftSide == buf.bandIn.front()) return leftSide;
  return mesh.winding(world(X0)) >= 0.5;
}

// The narrow-band writer of one top-level mesh: steps 1-4 of the header.
class MeshBandWriter final : public ObjectWriter {
 public:
  MeshBandWriter(const WriterContext& c, const MeshShape& mesh) {
    const ObjectDensity& density = *c.density;
    P_.mesh = &mesh;
    P_.rule = modelInfo(c.model).narrowBand;
    P_.g = *c.grid;
    P_.u = P_.g.voxelUnit();
    P_.scale = P_.g.spacing / P_.u;
    const double maxSpacing = std::max({P_.scale.x, P_.scale.y, P_.scale.z});
    // The band: where the model's density is not 0 or 1, and at least a little
    // more than one voxel spacing, which the interior fill relies on.
    const double support = density.supportRadius() / P_.u;
    const double shell = mesh.solid() ? 0.0 : 0.5 * mesh.thickness() / P_.u;
    P_.rb = static_cast<float>(std::max(support + shell, 1.01 * maxSpacing + shell));
    P_.H = &c.tables->halfSpace();
    P_.box = mesh.bounds();
    P_.entity = &density.entityTables();  // paper model; empty otherwise
    P_.reach = reachOf(P_.g, c.region, P_.box, double(P_.rb) * P_.u);
    // The band's signs read the feature tables: built beside the binning. (The
    // BVH is built only if a row needs a winding number.)
    if (!P_.reach.empty())
      tbb::parallel_invoke([&] { bin(); },
                           [&] { mesh.prepareFeatures(P_.rule == NarrowBandRule::EntityTables); });
  }

  // The narrow band writes its own slabs; the tiled pass knows bricks only.
  WriteMode mode() const override { return WriteMode::Own; }
  IndexBox reach() const override { return P_.reach; }

  VoxelizeStats write(const SlabView& slab, const std::function<void(double)>& progress) override {
    return withSampleType(slab.dtype, [&](auto t) {
      using T = decltype(t);
      switch (P_.rule) {
        case NarrowBandRule::HalfSpaceProfile:
          return writeSlab<T, NarrowBandRule::HalfSpaceProfile>(slab, progress);
        case NarrowBandRule::Step:
          return writeSlab<T, NarrowBandRule::Step>(slab, progress);
        case NarrowBandRule::EntityTables:
          return writeSlab<T, NarrowBandRule::EntityTables>(slab, progress);
        case NarrowBandRule::None:
          break;  // not made (MeshShape::fastWriter)
      }
      return VoxelizeStats{};
    });
  }

 private:
  // Step 1: vertices in voxel units relative to the grid origin, along the
  // grid's axes (the scatter's frame: voxel (i, j, k) at scale * (i, j, k)),
  // and the triangles that reach the writer's box binned
  // by group of slices (in triangle order), each with its slice range.
  void bin() {
    const MeshShape& mesh = *P_.mesh;
    const auto& V = mesh.vertices();
    const auto& Tr = mesh.triangles();
    const Grid& g = P_.g;
    const IndexBox& R = P_.reach;
    L_.resize(V.size());
    const Mat3 localFromWorld = glm::transpose(g.directions);
    const bool aligned = g.axisAligned();
    for (std::size_t i = 0; i < V.size(); ++i)
      L_[i] =
          glm::vec3(aligned ? (V[i] - g.origin) / P_.u : localFromWorld * (V[i] - g.origin) / P_.u);
    auto range = [&](const MeshShape::Tri& t, int a, std::int64_t& i0, std::int64_t& i1) {
      const double lo = double(std::min({L_[t[0]][a], L_[t[1]][a], L_[t[2]][a]})) - P_.rb;
      const double hi = double(std::max({L_[t[0]][a], L_[t[1]][a], L_[t[2]][a]})) + P_.rb;
      i0 = std::max<std::int64_t>(R.lo[a], ceilIndex(lo / P_.scale[a]));
      i1 = std::min<std::int64_t>(R.hi[a] - 1, floorIndex(hi / P_.scale[a]));
    };
    groupBase_ = R.lo[2] / kGroup;
    const std::int64_t groups = (R.hi[2] - 1) / kGroup - groupBase_ + 1;
    start_.assign(groups + 1, 0);
    slices_.assign(Tr.size(), {0, -1});
    for (std::size_t ti = 0; ti < Tr.size(); ++ti) {
      std::int64_t i0, i1, j0, j1, k0, k1;
      range(Tr[ti], 0, i0, i1);
      range(Tr[ti], 1, j0, j1);
      range(Tr[ti], 2, k0, k1);
      if (i0 > i1 || j0 > j1 || k0 > k1) continue;  // does not reach the box
      slices_[ti] = {std::int32_t(k0), std::int32_t(k1)};
      for (std::int64_t q = k0 / kGroup; q <= k1 / kGroup; ++q) ++start_[q - groupBase_ + 1];
    }
    for (std::int64_t q = 0; q < groups; ++q) start_[q + 1] += start_[q];
    bins_.resize(start_[groups]);
    std::vector<std::uint32_t> at(start_.begin(), start_.end() - 1);
    for (std::uint32_t ti = 0; ti < Tr.size(); ++ti) {
      const std::int64_t k0 = slices_[ti][0], k1 = slices_[ti][1];
      for (std::int64_t q = k0 / kGroup; k0 <= k1 && q <= k1 / kGroup; ++q)
        bins_[at[q - groupBase_]++] = ti;
    }
  }

  template <class T, NarrowBandRule Rule>
  VoxelizeStats writeSlab(const SlabView& slab, const std::function<void(double)>& progress) {
    const IndexBox box = P_.reach.intersected(slab.box);
    VoxelizeStats stats;
    if (box.empty()) return stats;
    const IndexBox& R = P_.reach;
    const std::size_t W = std::size_t(R.size(0)), H = std::size_t(R.size(1));
    const auto& Tr = P_.mesh->triangles();
    std::atomic<std::uint64_t> band{0}, interior{0};
    std::atomic<std::int64_t> done{0};
    const std::int64_t slices = box.size(2);
    T* const data = slab.as<T>();
    // Slices are independent: each task scatters and finishes whole slices.
    tbb::parallel_for(
        tbb::blocked_range<std::int64_t>(box.lo[2], box.hi[2], 1), [&](const auto& r) {
          SliceBuffers& buf = local_.local();
          if (buf.d2.size() != W * H) {
            buf.d2.assign(W * H, std::numeric_limits<float>::infinity());
            buf.tri.assign(W * H, 0);
            buf.words = std::size_t((W + kChunk * 64 - 1) / (kChunk * 64));
            buf.touched.assign(H * buf.words, 0);
          }
          std::uint64_t nBand = 0, nInterior = 0;
          for (std::int64_t k = r.begin(); k != r.end(); ++k) {
            // 2. Scatter the slice's triangles.
            // The bin's triangle setups serve each of its slices this
            // thread takes; a bin too large to keep them (a huge mesh on a
            // coarse grid) sets each triangle up per slice instead.
            const std::int64_t q = k / kGroup - groupBase_;
            const std::uint32_t first = start_[q], last = start_[q + 1];
            const bool cached = last - first <= kMaxCachedSetups;
            if (cached && buf.setupBin != q) {
              buf.setups.resize(last - first);
              for (std::uint32_t at = first; at < last; ++at) {
                const auto& t = Tr[bins_[at]];
                buf.setups[at - first] =
                    mesh_detail::setupTriangle(P_, L_[t[0]], L_[t[1]], L_[t[2]]);
              }
              buf.setupBin = q;
            }
            for (std::uint32_t at = first; at < last; ++at) {
              const std::uint32_t ti = bins_[at];
              if (k < slices_[ti][0] || k > slices_[ti][1]) continue;
              if (cached) {
                mesh_detail::scatterTriangle(P_, buf.setups[at - first], int(ti), k, buf);
              } else {
                const auto& t = Tr[ti];
                mesh_detail::scatterTriangle(
                    P_, mesh_detail::setupTriangle(P_, L_[t[0]], L_[t[1]], L_[t[2]]), int(ti), k,
                    buf);
              }
            }
            // 3, 4. The band voxels and the interior, row by row (a slab spans
            // the region's x and y range, so it holds every row of the reach);
            // each row's side at the reach's start chains to the next.
            int side = -1;
            for (std::int64_t j = R.lo[1]; j < R.hi[1]; ++j) {
              T* const line = data + slab.offset(slab.box.lo[0], j, k);
              side =
                  finishRow<T, Rule>(P_, j, k, buf, line, slab.box.lo[0], side, nBand, nInterior);
            }
            if (progress) {
              const std::int64_t d = ++done;
              if (100 * d / slices != 100 * (d - 1) / slices) progress(double(d) / double(slices));
            }
          }
          band += nBand;
          interior += nInterior;
        });
    stats.bandVoxels = band;
    stats.interiorVoxels = interior;
    return stats;
  }

  BandPass P_;
  std::vector<glm::vec3> L_;
  std::int64_t groupBase_ = 0;
  std::vector<std::uint32_t> start_, bins_;
  std::vector<std::array<std::int32_t, 2>> slices_;
  tbb::enumerable_thread_specific<SliceBuffers> local_;
};

}  // namespace

std::unique_ptr<ObjectWriter> MeshShape::fastWriter(const WriterContext& context) const {
  // A model without a narrow-band rule (exact) takes the generic writer, which integrates Eq. 1.
  if (modelInfo(context.model).narrowBand == NarrowBandRule::None) return nullptr;
  return std::make_unique<MeshBandWriter>(context, *this);
}

bool voxelizeMeshInto(Volume& volume, const MeshShape& mesh, Model model,
                      const ObjectDensity& density, const Eq1Tables& tables,
                      const std::function<void(double)>& progress, VoxelizeStats& stats) {
  if (modelInfo(model).narrowBand == NarrowBandRule::None) return false;
  const Grid& g = volume.grid();
  const WriterContext context{&g, g.box(), model, &density, &tables};
  MeshBandWriter writer(context, mesh);
  stats = writer.write(SlabView{g.box(), volume.dtype(), volume.data()}, progress);
  return true;
}

}  // namespace vs
