// 8-bit PNG images (spec: "Images: PNG, 8-bit sRGB").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vs {

/// 8-bit pixels, row 0 at the top, channels interleaved: 1 = gray, 3 = RGB
/// (2 = gray + alpha and 4 = RGBA are accepted too).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::uint8_t> pixels;  // width * height * channels

  std::uint8_t* at(int x, int y) {
    return pixels.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * channels;
  }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * channels;
  }
};

/// Writes atomically (io/atomic_file.h); the pixels are taken as sRGB.
void writePng(const Image& image, const std::string& path);

/// Reads any PNG as 8-bit: gray images give 1 channel (2 with alpha), colour
/// ones 3 (4 with alpha); palettes are expanded, 16-bit data reduced.
Image readPng(const std::string& path);

}  // namespace vs
