#include "volsample/core/volume.h"

#include <fmt/format.h>

#include <atomic>
#include <fstream>
#include <limits>
#include <string>

#include "volsample/core/error.h"

namespace vs {

std::string_view dtypeName(DType t) {
  switch (t) {
    case DType::UInt8:
      return "uint8";
    case DType::UInt16:
      return "uint16";
    case DType::Float32:
      return "float32";
  }
  return "?";
}

DType parseDType(std::string_view name) {
  if (name == "uint8") return DType::UInt8;
  if (name == "uint16") return DType::UInt16;
  if (name == "float32") return DType::Float32;
  throw Error(fmt::format("unknown dtype '{}' (expected uint8, uint16 or float32)", name));
}

std::size_t dtypeSize(DType t) {
  switch (t) {
    case DType::UInt8:
      return 1;
    case DType::UInt16:
      return 2;
    case DType::Float32:
      return 4;
  }
  return 1;
}

namespace {
// MemAvailable from /proc/meminfo in bytes; 0 when it cannot be read.
std::uint64_t availableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t value = 0;
  std::string unit;
  while (in >> key >> value >> unit) {
    if (key == "MemAvailable:") return value * 1024ull;
  }
  return 0;
}

std::string humanBytes(double b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (b >= 1024.0 && u < 6) {
    b /= 1024.0;
    ++u;
  }
  return fmt::format("{:.1f} {}", b, units[u]);
}
}  // namespace

namespace {
std::atomic<std::uint64_t> memoryCeiling{0};
}  // namespace

void setMemoryLimit(std::uint64_t bytes) { memoryCeiling.store(bytes); }
std::uint64_t memoryLimit() { return memoryCeiling.load(); }

void checkAllocation(std::uint64_t bytes, std::string_view what) {
  if (const std::uint64_t cap = memoryCeiling.load(); cap != 0 && bytes > cap)
    throw Error(fmt::format("{} needs {}, over the memory limit of {}", what,
                            humanBytes(double(bytes)), humanBytes(double(cap))));
  const std::uint64_t available = availableMemoryBytes();
  // Leave a quarter of what is free for the rest of the process and the OS.
  if (available != 0 && double(bytes) > 0.75 * double(available)) {
    throw Error(fmt::format("{} needs {} but only {} of memory is available", what,
                            humanBytes(double(bytes)), humanBytes(double(available))));
  }
}

Volume::Volume(const Grid& grid, DType dtype) : grid_(grid), dtype_(dtype) {
  for (int a = 0; a < 3; ++a) {
    if (grid.dims[a] <= 0)
      throw Error(fmt::format("grid dims must be positive, got [{}, {}, {}]", grid.dims[0],
                              grid.dims[1], grid.dims[2]));
  }
  const double total =
      double(grid.dims[0]) * double(grid.dims[1]) * double(grid.dims[2]) * double(dtypeSize(dtype));
  if (total > double(std::numeric_limits<std::int64_t>::max()) / 2)
    throw Error(fmt::format("grid [{}, {}, {}] is absurdly large ({})", grid.dims[0], grid.dims[1],
                            grid.dims[2], humanBytes(total)));
  checkAllocation(static_cast<std::uint64_t>(total),
                  fmt::format("a {}x{}x{} {} volume", grid.dims[0], grid.dims[1], grid.dims[2],
                              dtypeName(dtype)));
  bytes_ = ZeroedBuffer(static_cast<std::size_t>(total));
}

double Volume::density(std::size_t idx) const {
  switch (dtype_) {
    case DType::UInt8:
      return bytes_[idx] / 255.0;
    case DType::UInt16:
      return as<std::uint16_t>()[idx] / 65535.0;
    case DType::Float32:
      return as<float>()[idx];
  }
  return 0.0;
}

}  // namespace vs
