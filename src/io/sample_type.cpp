#include "volsample/io/sample_type.h"

#include <cstring>

namespace vs {

namespace {
template <class T>
float loadAs(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // unaligned-safe
  return static_cast<float>(v);
}
}  // namespace

std::string sampleTypeName(SampleType t) {
  const char* kind = t.kind == SampleKind::Signed     ? "int"
                     : t.kind == SampleKind::Unsigned ? "uint"
                                                      : "float";
  return kind + std::to_string(8 * t.size);
}

void samplesToFloat(const std::uint8_t* src, std::size_t count, SampleType t, float* dst) {
  for (std::size_t i = 0; i < count; ++i, src += t.size) {
    switch (t.kind) {
      case SampleKind::Signed:
        dst[i] = t.size == 1   ? loadAs<std::int8_t>(src)
                 : t.size == 2 ? loadAs<std::int16_t>(src)
                 : t.size == 4 ? loadAs<std::int32_t>(src)
                               : loadAs<std::int64_t>(src);
        break;
      case SampleKind::Unsigned:
        dst[i] = t.size == 1   ? loadAs<std::uint8_t>(src)
                 : t.size == 2 ? loadAs<std::uint16_t>(src)
                 : t.size == 4 ? loadAs<std::uint32_t>(src)
                               : loadAs<std::uint64_t>(src);
        break;
      case SampleKind::Float:
        dst[i] = t.size == 4 ? loadAs<float>(src) : loadAs<double>(src);
        break;
    }
  }
}

void swapSampleBytes(std::uint8_t* p, std::size_t count, std::size_t size) {
  switch (size) {
    case 2:
      for (std::size_t i = 0; i < count; ++i, p += 2) {
        std::uint16_t v;
        std::memcpy(&v, p, 2);
        v = __builtin_bswap16(v);
        std::memcpy(p, &v, 2);
      }
      break;
    case 4:
      for (std::size_t i = 0; i < count; ++i, p += 4) {
        std::uint32_t v;
        std::memcpy(&v, p, 4);
        v = __builtin_bswap32(v);
        std::memcpy(p, &v, 4);
      }
      break;
    case 8:
      for (std::size_t i = 0; i < count; ++i, p += 8) {
        std::uint64_t v;
        std::memcpy(&v, p, 8);
        v = __builtin_bswap64(v);
        std::memcpy(p, &v, 8);
      }
      break;
    default:  // 1 byte: nothing to swap
      break;
  }
}

}  // namespace vs
