// Exact cell fractions of a triangulated solid (cell_polyhedron.h), by the
// column form of the divergence theorem.
//
// Along the vertical line through (x, y) the solid's indicator is the signed
// count of the surface crossings above: chi(z) = sum of sign(n_z) over the
// crossings higher than z (a crossing whose outward normal points up has the
// inside below it). So for cell (i, j, k), with zlo = k - 1/2,
//   D = A_top + sum over the surface pieces P in the cell of
//       integral over P of (z - zlo) n_z dS,
// where A_top = integral of chi over the cell's top face = the sum of the
// signed projected areas (integral of n_z dS) of every piece above it in the
// column. Both integrals are exact for planar pieces: a piece's signed area
// by the shoelace fan, and z is linear on it, so the second is the area times
// z at the fan triangle's centroid.
//
// The constructor clips every triangle to the cells it crosses (layer by
// layer, then row, then cell, each by the two planes of that slab: the piece
// of a triangle in a cell depends on the triangle and the cell only), sums
// the pieces of each cell in triangle order and walks each column top-down,
// keeping the carry A_top. A cell no piece reaches has a constant indicator,
// so its value is the carry rounded to an integer (clamped to [0, 1]), and the
// carry restarts from that integer: rounding does not build up along a
// column, and the interior fills without geometry. What fill() reads is the
// result of that one global pass (per column: the crossed cells, their D and
// the value of the uncrossed run below each), so every block gives the same
// bits. Each triangle is clipped in coordinates relative to the integer cell
// of its first vertex, so moving the triangles by whole cells (exactly
// representable) moves the answer bit for bit.
#include "volsample/voxelize/cell_polyhedron.h"

#include <fmt/format.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "volsample/core/error.h"
#include "volsample/core/large_allocator.h"

namespace vs {

namespace {

// A clipped polygon: at most 3 + 6 vertices (each plane adds at most one).
struct Poly {
  std::array<Vec3, 12> p;
  int n = 0;
};

// Keeps the part of `in` with sign * (p[axis] - plane) >= 0. The crossing point
// of an edge is computed from its endpoints in a fixed order (lower coordinate
// first) and put exactly on the plane, so the two sides of a plane share it
// bit for bit (no gap, no overlap between neighbouring cells).
void clipPlane(const Poly& in, int axis, double plane, double sign, Poly& out) {
  out.n = 0;
  if (in.n == 0) return;
  for (int a = 0; a < in.n; ++a) {
    const Vec3& p = in.p[a];
    const Vec3& q = in.p[a + 1 == in.n ? 0 : a + 1];
    const double dp = sign * (p[axis] - plane), dq = sign * (q[axis] - plane);
    if (dp >= 0.0) out.p[out.n++] = p;
    if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) {
      const Vec3& lo = p[axis] < q[axis] ? p : q;
      const Vec3& hi = p[axis] < q[axis] ? q : p;
      const double t = (plane - lo[axis]) / (hi[axis] - lo[axis]);
      Vec3 x = lo + t * (hi - lo);
      x[axis] = plane;
      out.p[out.n++] = x;
    }
  }
}

// The slab of `in` between lo and hi on `axis`; an end that bounds the whole
// polygon is not clipped (first / last slab). Returns the result: `out`, or
// `in` itself when neither end clips.
const Poly& clipSlab(const Poly& in, int axis, double lo, double hi, bool clipLo, bool clipHi,
                     Poly& tmp, Poly& out) {
  if (clipLo && clipHi) {
    clipPlane(in, axis, lo, 1.0, tmp);
    clipPlane(tmp, axis, hi, -1.0, out);
  } else if (clipLo) {
    clipPlane(in, axis, lo, 1.0, out);
  } else if (clipHi) {
    clipPlane(in, axis, hi, -1.0, out);
  } else {
    return in;
  }
  return out;
}

// Cells [first, last] along an axis that a set with coordinates in [lo, hi]
// reaches, cell c being [c - 1/2, c + 1/2]: a set that only touches a plane
// from below is not in the cell above it, and a flat set on a plane belongs
// to the cell above the plane.
void cellRange(double lo, double hi, std::int64_t& first, std::int64_t& last) {
  first = static_cast<std::int64_t>(std::floor(lo + 0.5));
  last = std::max(first, static_cast<std::int64_t>(std::ceil(hi + 0.5)) - 1);
}

void polyRange(const Poly& poly, int axis, std::int64_t& first, std::int64_t& last) {
  double lo = poly.p[0][axis], hi = lo;
  for (int a = 1; a < poly.n; ++a) {
    lo = std::min(lo, poly.p[a][axis]);
    hi = std::max(hi, poly.p[a][axis]);
  }
  cellRange(lo, hi, first, last);
}

// f(piece, c) for every cell c along `axis` that `poly` reaches, with the
// part of `poly` in that cell's slab (maybe empty; in `buf`, or `poly` itself
// when no plane cuts it). `tmp` is scratch.
template <class F>
void forEachSlab(const Poly& poly, int axis, Poly& tmp, Poly& buf, F&& f) {
  std::int64_t c0, c1;
  polyRange(poly, axis, c0, c1);
  for (std::int64_t c = c0; c <= c1; ++c)
    f(clipSlab(poly, axis, double(c) - 0.5, double(c) + 0.5, c > c0, c < c1, tmp, buf), c);
}

// One triangle's piece in one cell: its signed projected area and its volume
// term (both in cells).
struct Piece {
  std::uint64_t key;  // column * 2^32 + (nz - 1 - k): columns ascending, k descending
  double area, vol;
};

// The constructor's arrays live a fraction of a second; at 128^3 they were
// most of a mesh command's page faults (large_allocator.h).
template <class T>
using Vector = std::vector<T, LargeAllocator<T>>;
using Pieces = Vector<Piece>;

// The signed projected area and volume term of a planar polygon whose cell
// has its bottom at height zlo (all coordinates in the same frame).
void pieceIntegrals(const Poly& poly, double zlo, double& area, double& vol) {
  area = 0.0, vol = 0.0;
  if (poly.n < 3) return;
  const Vec3& o = poly.p[0];
  for (int a = 1; a + 1 < poly.n; ++a) {
    const Vec3 u = poly.p[a] - o, v = poly.p[a + 1] - o;
    const double az = 0.5 * (u.x * v.y - u.y * v.x);  // exactly 0 for a vertical piece
    area += az;
    vol += az * ((o.z - zlo) + (u.z + v.z) / 3.0);
  }
}

}  // namespace

struct PolyhedronCells::Impl {
  IndexBox reach;
  // Per column (i fastest over reach), its crossed cells, k descending:
  // cells [colStart[c], colStart[c + 1]).
  Vector<std::uint64_t> colStart;
  Vector<std::int32_t> k;      // relative to reach.lo[2]
  Vector<double> d;            // the cell's fraction
  Vector<std::uint8_t> below;  // the value (0 / 1) of an uncrossed cell under it
  // The same cells by layer (k relative to reach.lo[2]), columns ascending:
  // entries [layerStart[k], layerStart[k + 1]) of layerCol (the column) and
  // layerCell (the index into k, d and below).
  Vector<std::uint64_t> layerStart;
  Vector<std::uint32_t> layerCol, layerCell;
};

PolyhedronCells::PolyhedronCells(TriangleList triangles) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (triangles.size() >= std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("cell fractions: too many triangles ({})", triangles.size()));
  // Beyond 2^40 cells a double no longer holds a cell plane and a fraction.
  constexpr double kFar = 1099511627776.0;
  Vec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (const Vec3& p : triangles[t]) {
      for (int a = 0; a < 3; ++a)
        if (!std::isfinite(p[a]) || std::abs(p[a]) > kFar)
          throw Error(
              fmt::format("cell fractions: triangle {} has a non-finite or far vertex ({}, {}, {})",
                          t, p.x, p.y, p.z));
      lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
  if (triangles.empty()) {
    m.colStart.assign(1, 0);
    return;
  }
  // A solid has a positive volume: a surface that encloses a negative one
  // was mapped by a reflection (a grid whose axes are left-handed) or
  // written inside out, and is turned round.
  {
    const Vec3 o = triangles[0][0];
    double vol = 0.0;
    for (const IndexTriangle& t : triangles)
      vol += glm::dot(t[0] - o, glm::cross(t[1] - o, t[2] - o));
    if (vol < 0.0)
      for (IndexTriangle& t : triangles) std::swap(t[1], t[2]);
  }
  // Every triangle's cells (cellRange) lie in [floor(lo + 1/2), floor(hi + 1/2)]:
  // a flat triangle on the top plane belongs to the cell above it.
  for (int a = 0; a < 3; ++a) {
    m.reach.lo[a] = static_cast<std::int64_t>(std::floor(lo[a] + 0.5));
    m.reach.hi[a] = static_cast<std::int64_t>(std::floor(hi[a] + 0.5)) + 1;
  }
  const std::int64_t nx = m.reach.size(0), ny = m.reach.size(1), nz = m.reach.size(2);
  if (nx * ny >= (std::int64_t(1) << 32) || nz >= (std::int64_t(1) << 31))
    throw Error(
        fmt::format("cell fractions: the surface spans too many cells ({} x {} x {})", nx, ny, nz));

  // 1. The pieces: every triangle clipped to the cells it crosses, per chunk
  // of triangles (so the chunks in order hold the pieces in triangle order),
  // into one growing array per thread (huge pages: large_allocator.h).
  constexpr std::size_t kChunk = 256;
  const std::size_t chunks = (triangles.size() + kChunk - 1) / kChunk;
  tbb::enumerable_thread_specific<Pieces> threadPieces;
  struct ChunkSpan {
    const Pieces* in = nullptr;
    std::size_t begin = 0, end = 0;
  };
  std::vector<ChunkSpan> chunkSpan(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t ch) {
    Pieces& out = threadPieces.local();
    if (out.capacity() == 0) out.reserve((kLargeBytes + sizeof(Piece) - 1) / sizeof(Piece));
    const std::size_t begin = out.size();
    Poly tri, layerBuf, rowBuf, cellBuf, tmp;
    const std::size_t tEnd = std::min(triangles.size(), (ch + 1) * kChunk);
    for (std::size_t t = ch * kChunk; t != tEnd; ++t) {
      // Coordinates relative to the integer cell of the first vertex.
      const Vec3 anchor = glm::floor(triangles[t][0] + 0.5);
      tri.n = 3;
      for (int a = 0; a < 3; ++a) tri.p[a] = triangles[t][a] - anchor;
      forEachSlab(tri, 2, tmp, layerBuf, [&](const Poly& layer, std::int64_t k) {
        if (layer.n == 0) return;
        forEachSlab(layer, 1, tmp, rowBuf, [&](const Poly& row, std::int64_t j) {
          if (row.n == 0) return;
          forEachSlab(row, 0, tmp, cellBuf, [&](const Poly& cell, std::int64_t i) {
            // Every cell the triangle reaches gets a piece, even a flat or
            // empty one: it marks the cell as crossed.
            Piece piece;
            pieceIntegrals(cell, double(k) - 0.5, piece.area, piece.vol);
            const std::int64_t gi = i + std::int64_t(anchor.x) - m.reach.lo[0];
            const std::int64_t gj = j + std::int64_t(anchor.y) - m.reach.lo[1];
            const std::int64_t gk = k + std::int64_t(anchor.z) - m.reach.lo[2];
            // (Only a vertex within rounding of a plane, far from the anchor,
            // can land a cell beyond the reach; its piece is empty.)
            if (gi < 0 || gi >= nx || gj < 0 || gj >= ny || gk < 0 || gk >= nz) return;
            piece.key = (std::uint64_t(gj * nx + gi) << 32) | std::uint64_t(nz - 1 - gk);
            out.push_back(piece);
          });
        });
      });
    }
    chunkSpan[ch] = {&out, begin, out.size()};
  });
  // A total order (cell, then triangle), so the sums below do not depend on
  // the threads: the chunks hold the pieces in triangle order; a stable
  // counting sort by column, then a stable insertion sort of each (short)
  // column by layer, orders them by key.
  Pieces pieces;
  Vector<std::uint64_t> colAt(std::size_t(nx * ny) + 1, 0);
  {
    std::size_t total = 0;
    for (const ChunkSpan& c : chunkSpan) {
      total += c.end - c.begin;
      for (std::size_t q = c.begin; q != c.end; ++q) ++colAt[((*c.in)[q].key >> 32) + 1];
    }
    for (std::size_t q = 0; q + 1 < colAt.size(); ++q) colAt[q + 1] += colAt[q];
    pieces.resize(total);
    Vector<std::uint64_t> at(colAt.begin(), colAt.end() - 1);
    for (const ChunkSpan& c : chunkSpan)
      for (std::size_t q = c.begin; q != c.end; ++q) {
        const Piece& p = (*c.in)[q];
        pieces[at[p.key >> 32]++] = p;
      }
    threadPieces.clear();
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(nx * ny), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t c = r.begin(); c != r.end(); ++c) {
                        Piece* const first = pieces.data() + colAt[c];
                        Piece* const last = pieces.data() + colAt[c + 1];
                        if (last - first > 64) {
                          std::stable_sort(first, last, [](const Piece& a, const Piece& b) {
                            return a.key < b.key;
                          });
                          continue;
                        }
                        for (Piece* p = first + 1; p < last; ++p) {
                          const Piece x = *p;
                          Piece* q = p;
                          for (; q > first && q[-1].key > x.key; --q) *q = q[-1];
                          *q = x;
                        }
                      }
                    });
  Vector<std::uint64_t>().swap(colAt);

  // 2. The cells: each cell's pieces summed in triangle order, per column.
  Vector<double> area;
  area.reserve(pieces.size()), m.k.reserve(pieces.size()), m.d.reserve(pieces.size());
  m.colStart.assign(std::size_t(nx * ny) + 1, 0);
  for (std::size_t p = 0; p < pieces.size();) {
    std::size_t q = p;
    double a = 0.0, v = 0.0;
    for (; q < pieces.size() && pieces[q].key == pieces[p].key; ++q)
      a += pieces[q].area, v += pieces[q].vol;
    const std::uint64_t col = pieces[p].key >> 32;
    m.colStart[col + 1]++;
    m.k.push_back(static_cast<std::int32_t>(nz - 1 - std::int64_t(pieces[p].key & 0xffffffffu)));
    m.d.push_back(v);
    area.push_back(a);
    p = q;
  }
  Pieces().swap(pieces);
  for (std::size_t c = 0; c + 1 < m.colStart.size(); ++c) m.colStart[c + 1] += m.colStart[c];

  // 3. The columns top-down: D = A_top + the cell's volume term, and the
  // carry through uncrossed cells is an integer.
  m.below.resize(m.k.size());
  tbb::parallel_for(std::size_t(0), std::size_t(nx * ny), [&](std::size_t c) {
    double carry = 0.0;
    std::int64_t above = nz;  // the previous crossed cell (k), nz above the top
    for (std::uint64_t e = m.colStart[c]; e < m.colStart[c + 1]; ++e) {
      if (m.k[e] + 1 < above) carry = std::round(carry);  // an uncrossed cell between
      m.d[e] = std::clamp(carry + m.d[e], 0.0, 1.0);
      carry += area[e];
      m.below[e] = std::round(carry) >= 1.0 ? 1 : 0;
      above = m.k[e];
    }
  });

  // 4. The layer index fill() walks.
  if (m.k.size() >= std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("cell fractions: too many crossed cells ({})", m.k.size()));
  m.layerStart.assign(std::size_t(nz) + 1, 0);
  for (std::int32_t k : m.k) m.layerStart[std::size_t(k) + 1]++;
  for (std::size_t k = 0; k + 1 < m.layerStart.size(); ++k) m.layerStart[k + 1] += m.layerStart[k];
  m.layerCol.resize(m.k.size());
  m.layerCell.resize(m.k.size());
  Vector<std::uint64_t> next(m.layerStart.begin(), m.layerStart.end() - 1);
  for (std::size_t c = 0; c + 1 < m.colStart.size(); ++c)
    for (std::uint64_t e = m.colStart[c]; e < m.colStart[c + 1]; ++e) {
      const std::uint64_t at = next[std::size_t(m.k[e])]++;
      m.layerCol[at] = static_cast<std::uint32_t>(c);
      m.layerCell[at] = static_cast<std::uint32_t>(e);
    }
}

PolyhedronCells::~PolyhedronCells() = default;
PolyhedronCells::PolyhedronCells(PolyhedronCells&&) noexcept = default;
PolyhedronCells& PolyhedronCells::operator=(PolyhedronCells&&) noexcept = default;

IndexBox PolyhedronCells::reach() const { return impl_->reach; }

std::size_t PolyhedronCells::crossedCells() const { return impl_->k.size(); }

void PolyhedronCells::fill(const IndexBox& block, std::span<double> out) const {
  const Impl& m = *impl_;
  if (out.size() != std::size_t(block.voxelCount()))
    throw Error(fmt::format("cell fractions: {} values for a block of {} cells", out.size(),
                            block.voxelCount()));
  const IndexBox b = block.intersected(m.reach);
  if (b != block) std::fill(out.begin(), out.end(), 0.0);  // else every cell is written below
  if (b.empty()) return;
  const std::int64_t rnx = m.reach.size(0);
  const std::int64_t bx = block.size(0), by = block.size(1);
  const std::int64_t cx = b.size(0), cy = b.size(1);
  // The value of the uncrossed cells of the current layer, per column of b:
  // at the top, that under the nearest crossed cell above (0 if none); one
  // layer down, it changes only in the columns crossed in the layer above.
  std::vector<double> state(std::size_t(cx * cy));
  const std::int32_t top = static_cast<std::int32_t>(b.hi[2] - 1 - m.reach.lo[2]);
  for (std::int64_t j = 0; j < cy; ++j)
    for (std::int64_t i = 0; i < cx; ++i) {
      const std::size_t c =
          std::size_t((b.lo[1] - m.reach.lo[1] + j) * rnx + (b.lo[0] - m.reach.lo[0] + i));
      const auto first = m.k.begin() + std::ptrdiff_t(m.colStart[c]);
      const auto last = m.k.begin() + std::ptrdiff_t(m.colStart[c + 1]);
      // k descending: [first, above) are the crossed cells above the block.
      const auto above = std::lower_bound(first, last, top, std::greater<std::int32_t>());
      state[std::size_t(j * cx + i)] =
          above == first ? 0.0 : double(m.below[std::size_t(above - m.k.begin()) - 1]);
    }
  for (std::int64_t kk = b.hi[2] - 1; kk >= b.lo[2]; --kk) {
    const std::size_t k = std::size_t(kk - m.reach.lo[2]);
    double* layer = out.data() + (kk - block.lo[2]) * bx * by;
    for (std::int64_t j = 0; j < cy; ++j) {
      double* row = layer + (b.lo[1] - block.lo[1] + j) * bx + (b.lo[0] - block.lo[0]);
      const double* s = state.data() + j * cx;
      std::copy(s, s + cx, row);
      // The crossed cells of this row: columns [c0, c0 + cx).
      const std::uint32_t c0 = static_cast<std::uint32_t>((b.lo[1] - m.reach.lo[1] + j) * rnx +
                                                          (b.lo[0] - m.reach.lo[0]));
      const auto first = m.layerCol.begin() + std::ptrdiff_t(m.layerStart[k]);
      const auto last = m.layerCol.begin() + std::ptrdiff_t(m.layerStart[k + 1]);
      for (auto it = std::lower_bound(first, last, c0); it != last && *it < c0 + cx; ++it) {
        const std::uint32_t e = m.layerCell[std::size_t(it - m.layerCol.begin())];
        const std::size_t i = *it - c0;
        row[i] = m.d[e];
        state[std::size_t(j * cx) + i] = m.below[e];
      }
    }
  }
}

}  // namespace vs
