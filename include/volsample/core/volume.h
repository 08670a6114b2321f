// Dense volume storage: a Grid plus densities stored as uint8, uint16 or float32.
//
// Value mapping (docs/INTERFACE.md "Conventions"): density D in [0, 1] is stored as
// round(255 D) for uint8, round(65535 D) for uint16 and D itself for float32.
// Volumes read from files (NRRD, NIfTI) may hold other sample types and
// arbitrary ranges; they are converted to float32 on load and keep their raw
// values (no remapping), see io/.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/core/zeroed_buffer.h"

namespace vs {

enum class DType { UInt8, UInt16, Float32 };

std::string_view dtypeName(DType t);      // "uint8", "uint16", "float32"
DType parseDType(std::string_view name);  // throws vs::Error on unknown names
std::size_t dtypeSize(DType t);

/// Quantize a density in [0, 1] to the stored integer (spec value mapping).
// In double, where 255 d and 65535 d are exact for any float d, so ties round
// the way round() says. NaN (from a file's float values) stores as 0: `!(d > 0)`
// catches it, where converting it would be undefined behaviour.
inline std::uint8_t quantizeU8(float d) {
  const double x = !(d > 0.f) ? 0.0 : (d > 1.f ? 1.0 : double(d));
  return static_cast<std::uint8_t>(x * 255.0 + 0.5);
}
inline std::uint16_t quantizeU16(float d) {
  const double x = !(d > 0.f) ? 0.0 : (d > 1.f ? 1.0 : double(d));
  return static_cast<std::uint16_t>(x * 65535.0 + 0.5);
}

/// The stored value of density d for sample type T (uint8_t, uint16_t or float).
template <class T>
T quantizeAs(float d) {
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    return quantizeU8(d);
  } else if constexpr (std::is_same_v<T, std::uint16_t>) {
    return quantizeU16(d);
  } else {
    return d < 0.f ? 0.f : (d > 1.f ? 1.f : d);
  }
}
/// The stored value of density 1 (deep inside) for sample type T.
template <class T>
constexpr T fullDensityAs() {
  if constexpr (std::is_same_v<T, float>) {
    return 1.0f;
  } else {
    return std::numeric_limits<T>::max();
  }
}

/// f(T{}) with T the sample type of `t` (uint8_t, uint16_t or float): the one
/// switch for code templated on the sample type.
template <class F>
decltype(auto) withSampleType(DType t, F&& f) {
  switch (t) {
    case DType::UInt8:
      return f(std::uint8_t{});
    case DType::UInt16:
      return f(std::uint16_t{});
    case DType::Float32:
      break;
  }
  return f(float{});
}

class Volume {
 public:
  Volume() = default;
  /// Allocates a zero-filled volume. Checks the size against available memory
  /// first and throws vs::Error stating the size when it does not fit.
  Volume(const Grid& grid, DType dtype);

  const Grid& grid() const { return grid_; }
  DType dtype() const { return dtype_; }
  std::size_t byteSize() const { return bytes_.size(); }

  /// Raw storage (dims[0]*dims[1]*dims[2] samples of dtype(), i fastest).
  std::uint8_t* data() { return bytes_.data(); }
  const std::uint8_t* data() const { return bytes_.data(); }
  template <class T>
  T* as() {
    return reinterpret_cast<T*>(bytes_.data());
  }
  template <class T>
  const T* as() const {
    return reinterpret_cast<const T*>(bytes_.data());
  }

  /// Sample value at linear index converted to double: for integer types the
  /// stored integer divided by its maximum (the density), for float32 the value.
  double density(std::size_t linearIndex) const;
  double density(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return density(grid_.linear(i, j, k));
  }

  /// Free-form key/value pairs carried into the NRRD header (sorted, so output
  /// is deterministic), e.g. per-object surface thresholds of the paper model.
  std::map<std::string, std::string>& metadata() { return metadata_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }

  /// The sample type the file it was read from stores ("uint8", "int16",
  /// "float64", ...: what the file holds, dtype() is what it was converted
  /// to), set by the readers; empty for a volume made in memory.
  const std::string& storedType() const { return storedType_; }
  void setStoredType(std::string type) { storedType_ = std::move(type); }

 private:
  Grid grid_;
  DType dtype_ = DType::UInt8;
  ZeroedBuffer bytes_;  // zero pages until first written (zeroed_buffer.h)
  std::map<std::string, std::string> metadata_;
  std::string storedType_;
};

/// Throws vs::Error when a volume of `bytes` does not fit in the memory this
/// machine has available (MemAvailable) or exceeds sane limits; the message
/// states the requested size. `what` names the thing being allocated.
void checkAllocation(std::uint64_t bytes, std::string_view what);

/// Lowers the ceiling checkAllocation applies (bytes; 0 = only the machine's
/// available memory). The fuzz targets set it so that a header asking for
/// gigabytes is refused as it would be on a small machine; a service can use
/// it to bound one request. Process-wide; set it before any work starts.
void setMemoryLimit(std::uint64_t bytes);
std::uint64_t memoryLimit();

}  // namespace vs
