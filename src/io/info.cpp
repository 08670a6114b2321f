#include "volsample/io/info.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>

namespace vs {

namespace {

struct Stats {
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  double sum = 0;
  std::size_t count = 0;  // finite values
  std::size_t nan = 0;
  std::size_t partial = 0;  // density strictly between 0 and 1
};

template <class T>
Stats statsOf(const T* p, std::size_t n, double toDensity) {
  Stats s;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = double(p[i]);
    if (std::isnan(v)) {
      ++s.nan;
      continue;
    }
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
    s.sum += v;
    ++s.count;
    const double d = v * toDensity;
    if (d > 0 && d < 1) ++s.partial;
  }
  return s;
}

std::string humanBytes(double b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  int u = 0;
  while (b >= 1024.0 && u < 4) {
    b /= 1024.0;
    ++u;
  }
  return fmt::format("{:.1f} {}", b, units[u]);
}

// volsample's own outputs say so in volsample_* keys; a volume made in memory
// holds densities by the library's convention (Volume::density). Anything
// else read from a file (a scan) holds raw values until it is windowed.
bool holdsDensities(const Volume& volume) {
  if (volume.storedType().empty()) return true;
  for (const auto& entry : volume.metadata())
    if (entry.first.rfind("volsample_", 0) == 0) return true;
  return false;
}

}  // namespace

std::string describeVolume(const Volume& volume) {
  const Grid& g = volume.grid();
  std::string out;
  auto add = std::back_inserter(out);
  fmt::format_to(add, "dimensions: {} x {} x {} ({} voxels)\n", g.dims[0], g.dims[1], g.dims[2],
                 g.voxelCount());
  fmt::format_to(add, "spacing:    {} x {} x {}\n", g.spacing.x, g.spacing.y, g.spacing.z);
  fmt::format_to(add, "origin:     ({}, {}, {})  (centre of voxel 0,0,0)\n", g.origin.x, g.origin.y,
                 g.origin.z);
  if (!g.axisAligned()) {
    const Mat3& d = g.directions;
    fmt::format_to(add,
                   "directions: i ({:.9g}, {:.9g}, {:.9g}), j ({:.9g}, {:.9g}, {:.9g}), k ({:.9g}, "
                   "{:.9g}, {:.9g})\n",
                   d[0].x, d[0].y, d[0].z, d[1].x, d[1].y, d[1].z, d[2].x, d[2].y, d[2].z);
  }
  if (g.voxelCount() > 0) {
    const Vec3 last = g.worldFromIndex(g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1);
    fmt::format_to(add, "extent:     ({}, {}, {}) to ({}, {}, {})  (voxel centres)\n", g.origin.x,
                   g.origin.y, g.origin.z, last.x, last.y, last.z);
  }
  // The file's own sample type; what the reader converted it to when that differs.
  const std::string_view inMemory = dtypeName(volume.dtype());
  const std::string_view stored =
      volume.storedType().empty() ? inMemory : std::string_view(volume.storedType());
  if (stored == inMemory)
    fmt::format_to(add, "dtype:      {} ({})\n", stored, humanBytes(double(volume.byteSize())));
  else
    fmt::format_to(add, "dtype:      {} (as stored; read as {}, {})\n", stored, inMemory,
                   humanBytes(double(volume.byteSize())));
  const bool density = holdsDensities(volume);

  const std::size_t n = volume.byteSize() / dtypeSize(volume.dtype());
  Stats s;
  double toDensity = 1.0;
  switch (volume.dtype()) {
    case DType::UInt8:
      toDensity = 1.0 / 255.0;
      s = statsOf(volume.as<std::uint8_t>(), n, toDensity);
      break;
    case DType::UInt16:
      toDensity = 1.0 / 65535.0;
      s = statsOf(volume.as<std::uint16_t>(), n, toDensity);
      break;
    case DType::Float32:
      s = statsOf(volume.as<float>(), n, toDensity);
      break;
  }
  if (s.count > 0 && !density) {
    fmt::format_to(add, "value range (raw): min {:.6g}, max {:.6g}, mean {:.6g}\n", s.min, s.max,
                   s.sum / double(s.count));
  } else if (s.count > 0) {
    const double mean = s.sum / double(s.count);
    fmt::format_to(add, "stored:     min {:.6g}, max {:.6g}, mean {:.6g}\n", s.min, s.max, mean);
    fmt::format_to(add, "density:    min {:.6g}, max {:.6g}, mean {:.6g}\n", s.min * toDensity,
                   s.max * toDensity, mean * toDensity);
    fmt::format_to(add, "partial:    {} voxels strictly between 0 and 1 ({:.3g}%)\n", s.partial,
                   100.0 * double(s.partial) / double(n));
  } else {
    fmt::format_to(add, "stored:     no finite values\n");
  }
  if (s.nan > 0) fmt::format_to(add, "NaN:        {} voxels\n", s.nan);
  if (volume.metadata().empty()) {
    fmt::format_to(add, "metadata:   none\n");
  } else {
    fmt::format_to(add, "metadata:   {} key(s)\n", volume.metadata().size());
    for (const auto& [key, value] : volume.metadata())
      fmt::format_to(add, "  {} = {}\n", key, value);
  }
  return out;
}

}  // namespace vs
