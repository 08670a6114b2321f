#include "volsample/voxelizer.h"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <thread>

#include "volsample/error.h"
#include "volsample/mesh/mesh_voxelizer.h"

namespace vs {

namespace {

constexpr int kBx = 8, kBy = 4, kBz = 4;  // brick size in voxels

struct Range3 {
  std::int64_t lo[3], hi[3];  // voxel index range [lo, hi)
};

// Band runs are evaluated in chunks of this many voxels (a multiple of the
// brick width, so chunks start on brick boundaries as runAt() requires).
constexpr int kChunk = 32 * kBx;

// A maximal run of bricks of one class along a brick row.
struct BrickRun {
  std::int64_t i0, i1;  // voxel range [i0, i1)
  signed char cls;      // -1 outside, 0 band, 1 inside
};

// What the workers share: read-only while they run.
template <class T>
struct ObjectPass {
  T* data;
  const ObjectDensity* density;
  Grid grid;
  Range3 r;
  std::int64_t nbx, nby;
  double cull;
  // World x of the voxels and of the brick centres, the same for every row.
  // Voxels are placed brick by brick (brick start + i * spacing), the
  // arithmetic of the density models' row(), so results do not depend on how
  // long the runs handed to runAt() are.
  std::vector<double> voxelX, brickX;
};

// Per-task scratch space and counters.
struct Worker {
  std::vector<double> dist;
  std::vector<signed char> cls;
  std::vector<BrickRun> runs;
  float buf[kChunk];
  std::uint64_t band = 0, interior = 0, skipped = 0;
};

// Steps 2 and 3 for one brick row. The pass's values are copied into locals
// first: a store through T* (a character type for uint8) may alias anything,
// so values read through references would be reloaded after every store.
template <class T>
void writeBrickRow(const ObjectPass<T>& pass, std::int64_t row, Worker& w) {
  const Grid& g = pass.grid;
  const ObjectDensity& density = *pass.density;
  const std::int64_t nbx = pass.nbx, lo0 = pass.r.lo[0], hi0 = pass.r.hi[0];
  const std::int64_t by = row % pass.nby, bz = row / pass.nby;
  const std::int64_t j0 = pass.r.lo[1] + by * kBy, j1 = std::min(j0 + kBy, pass.r.hi[1]);
  const std::int64_t k0 = pass.r.lo[2] + bz * kBz, k1 = std::min(k0 + kBz, pass.r.hi[2]);
  const double cull = pass.cull, dx = g.spacing.x;
  const double* voxelX = pass.voxelX.data();
  T* const data = pass.data;

  // 2. Classify the bricks by the distance at their centres (-1 outside,
  // 1 inside, 0 band) and merge them into runs, so that each voxel row below
  // is a handful of fills and runAt() calls.
  const Vec3 centre =
      g.worldFromIndex(Vec3(double(lo0), j0 + 0.5 * (kBy - 1), k0 + 0.5 * (kBz - 1)));
  density.distancesAt(pass.brickX.data(), centre.y, centre.z, static_cast<int>(nbx), w.dist.data());
  signed char* const cls = w.cls.data();
  for (std::int64_t bx = 0; bx < nbx; ++bx) {
    const double d = w.dist[bx];
    cls[bx] = static_cast<signed char>((d <= -cull) - (d >= cull));
  }
  std::vector<BrickRun>& runs = w.runs;
  runs.clear();
  for (std::int64_t bx = 0; bx < nbx;) {
    std::int64_t end = bx + 1;
    while (end < nbx && cls[end] == cls[bx]) ++end;
    runs.push_back({lo0 + bx * kBx, std::min(lo0 + end * kBx, hi0), cls[bx]});
    if (cls[bx] == -1) w.skipped += static_cast<std::uint64_t>(end - bx);
    bx = end;
  }

  // 3. Fill the inside runs, evaluate the band runs.
  std::uint64_t band = 0, interior = 0;
  for (std::int64_t k = k0; k < k1; ++k) {
    for (std::int64_t j = j0; j < j1; ++j) {
      T* const line = data + g.linear(0, j, k);
      const double y = g.origin.y + g.spacing.y * double(j);  // worldFromIndex(., j, k)
      const double z = g.origin.z + g.spacing.z * double(k);
      for (const BrickRun& run : runs) {
        if (run.cls == 1) {
          // 3a. Deep inside: fill the whole run at memory speed.
          std::fill(line + run.i0, line + run.i1, fullDensityAs<T>());
          interior += static_cast<std::uint64_t>(run.i1 - run.i0);
        } else if (run.cls == 0) {
          // 3b. Band: evaluate the model along the run, a chunk at a time.
          for (std::int64_t c0 = run.i0; c0 < run.i1; c0 += kChunk) {
            const int n = static_cast<int>(std::min<std::int64_t>(kChunk, run.i1 - c0));
            density.runAt(voxelX + (c0 - lo0), y, z, dx, kBx, n, w.buf);
            T* const out = line + c0;
            for (int i = 0; i < n; ++i) out[i] = std::max(out[i], quantizeAs<T>(w.buf[i]));
          }
          band += static_cast<std::uint64_t>(run.i1 - run.i0);
        }
      }
    }
  }
  w.band += band;
  w.interior += interior;
}

template <class T>
VoxelizeStats writeObject(Volume& vol, const ObjectDensity& density,
                          const std::function<void(double)>& progress) {
  const Grid& g = vol.grid();
  VoxelizeStats stats;

  // 1. The voxels the filter can reach: bounds dilated by the support radius.
  const Aabb b = density.shape().bounds().dilated(density.supportRadius());
  Range3 r;
  for (int a = 0; a < 3; ++a) {
    const double lo = (b.lo[a] - g.origin[a]) / g.spacing[a];
    const double hi = (b.hi[a] - g.origin[a]) / g.spacing[a];
    r.lo[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(lo)), 0, g.dims[a]);
    r.hi[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(hi)) + 1, 0, g.dims[a]);
    if (!(lo < 1e18 && hi > -1e18)) return stats;  // non-finite bounds: nothing to do
    if (r.hi[a] <= r.lo[a]) return stats;
  }
  ObjectPass<T> pass{vol.as<T>(), &density, g, r, 0, 0, 0.0, {}, {}};
  pass.nbx = (r.hi[0] - r.lo[0] + kBx - 1) / kBx;
  pass.nby = (r.hi[1] - r.lo[1] + kBy - 1) / kBy;
  const std::int64_t nbz = (r.hi[2] - r.lo[2] + kBz - 1) / kBz;
  const std::int64_t rows = pass.nby * nbz;
  // 2. A brick whose centre is farther than this from the surface has constant
  // density: the filter support plus the brick's half diagonal.
  const double halfDiag = 0.5 * glm::length(Vec3(kBx, kBy, kBz) * g.spacing);
  pass.cull = density.supportRadius() + halfDiag;
  pass.voxelX.resize(static_cast<std::size_t>(pass.nbx * kBx));
  pass.brickX.resize(static_cast<std::size_t>(pass.nbx));
  for (std::int64_t bx = 0; bx < pass.nbx; ++bx) {
    const std::int64_t i0 = r.lo[0] + bx * kBx;
    const double x0 = g.worldFromIndex(i0, 0, 0).x;
    for (int i = 0; i < kBx; ++i) pass.voxelX[bx * kBx + i] = x0 + g.spacing.x * double(i);
    pass.brickX[bx] = g.worldFromIndex(Vec3(i0 + 0.5 * (kBx - 1), 0, 0)).x;
  }

  std::atomic<std::uint64_t> band{0}, interior{0}, skipped{0};
  std::atomic<std::int64_t> done{0};
  std::atomic<int> reported{0};
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 1), [&](const auto& range) {
    Worker w;
    w.dist.resize(static_cast<std::size_t>(pass.nbx));
    w.cls.resize(static_cast<std::size_t>(pass.nbx));
    w.runs.reserve(static_cast<std::size_t>(pass.nbx));
    for (std::int64_t row = range.begin(); row != range.end(); ++row) {
      writeBrickRow(pass, row, w);
      if (progress) {
        const std::int64_t d = ++done;
        const int pct = static_cast<int>(100 * d / rows);
        int prev = reported.load();
        while (pct > prev && !reported.compare_exchange_weak(prev, pct)) {
        }
        if (pct > prev) progress(double(d) / double(rows));
      }
    }
    band += w.band;
    interior += w.interior;
    skipped += w.skipped;
  });
  stats.bandVoxels = band;
  stats.interiorVoxels = interior;
  stats.skippedBricks = skipped;
  return stats;
}

}  // namespace

VoxelizeStats voxelizeInto(Volume& volume, const ObjectDensity& density,
                           const std::function<void(double)>& progress) {
  switch (volume.dtype()) {
    case DType::UInt8:
      return writeObject<std::uint8_t>(volume, density, progress);
    case DType::UInt16:
      return writeObject<std::uint16_t>(volume, density, progress);
    case DType::Float32:
      return writeObject<float>(volume, density, progress);
  }
  return {};
}

VoxelizeResult voxelize(const Grid& grid, const std::vector<Object>& objects,
                        const VoxelizeOptions& options) {
  if (options.threads < 0)
    throw Error(fmt::format("--threads must be >= 0 (got {})", options.threads));
  const Filter filter(options.filter);
  auto tables = Eq1Tables::forFilter(filter);
  const double u = grid.voxelUnit();

  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));

  VoxelizeResult result{Volume(grid, options.dtype), {}, {}};
  Volume& vol = result.volume;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const Object& obj = objects[o];
    std::unique_ptr<ObjectDensity> densityPtr;
    try {
      densityPtr = std::make_unique<ObjectDensity>(obj, options.model, tables, u);
    } catch (const Error& e) {
      throw Error(fmt::format("objects[{}] ({}): {}", o, obj.type, e.what()));
    }
    const ObjectDensity& density = *densityPtr;
    const std::string label = fmt::format("object {}/{} ({})", o + 1, objects.size(),
                                          obj.name.empty() ? obj.type : obj.name);
    std::function<void(double)> progress;
    if (options.progress) progress = [&](double f) { options.progress(f, label); };
    // A mesh at the top level takes the narrow-band mesh path (mesh_voxelizer.h).
    VoxelizeStats s;
    const auto* mesh = obj.isCsg ? nullptr : dynamic_cast<const MeshShape*>(obj.shape.get());
    if (!mesh || !voxelizeMeshInto(vol, *mesh, options.model, density, *tables, progress, s))
      s = voxelizeInto(vol, density, progress);
    result.stats.bandVoxels += s.bandVoxels;
    result.stats.interiorVoxels += s.interiorVoxels;
    result.stats.skippedBricks += s.skippedBricks;
    result.objects.push_back({obj.name, obj.type, density.surfaceDensity()});
  }

  // Provenance and per-object thresholds in the header (the renderer reads them).
  auto& md = vol.metadata();
  md["volsample_model"] = std::string(modelName(options.model));
  md["volsample_filter"] = std::string(kernelName(filter.kernel()));
  md["volsample_filter_radius"] = fmt::format("{:g}", filter.radius());
  if (filter.kernel() == Kernel::Gaussian)
    md["volsample_filter_sigma"] = fmt::format("{:g}", filter.sigma());
  md["volsample_objects"] = fmt::format("{}", objects.size());
  for (std::size_t o = 0; o < result.objects.size(); ++o) {
    const ObjectInfo& info = result.objects[o];
    md[fmt::format("volsample_object{}_type", o)] = info.type;
    if (!info.name.empty()) md[fmt::format("volsample_object{}_name", o)] = info.name;
    md[fmt::format("volsample_object{}_threshold", o)] = fmt::format("{:.9g}", info.surfaceDensity);
  }
  return result;
}

}  // namespace vs
