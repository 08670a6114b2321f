// Sample types of volume files (NRRD, NIfTI) and their conversion to float.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace vs {

enum class SampleKind { Signed, Unsigned, Float };

struct SampleType {
  SampleKind kind;
  int size;  // bytes: 1, 2, 4 or 8
};

/// "int8", "uint8", "int16", ..., "float32", "float64" (Volume::storedType).
std::string sampleTypeName(SampleType t);

/// Converts `count` native-endian samples of type `t` to float.
void samplesToFloat(const std::uint8_t* src, std::size_t count, SampleType t, float* dst);

/// Reverses the byte order of `count` samples of `size` bytes (1, 2, 4 or 8;
/// 1 leaves them) in place: big-endian files and hosts.
void swapSampleBytes(std::uint8_t* p, std::size_t count, std::size_t size);

}  // namespace vs
