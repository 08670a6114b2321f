#include "volsample/io/pfm.h"

#include <fmt/format.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "volsample/core/error.h"
#include "volsample/io/atomic_file.h"

namespace vs {

namespace {

std::uint32_t byteswap32(std::uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xFF00u) | ((v << 8) & 0xFF0000u) | (v << 24);
}

}  // namespace

void writePfm(const PfmImage& image, const std::string& path) {
  if (image.channels != 1 && image.channels != 3)
    throw Error(fmt::format("{}: PFM needs 1 or 3 channels (got {})", path, image.channels));
  const std::size_t row = std::size_t(image.width) * image.channels;
  if (image.pixels.size() != row * std::size_t(image.height))
    throw Error(
        fmt::format("{}: PFM pixel count does not match {}x{}", path, image.width, image.height));
  AtomicFile f(path);
  const std::string header = fmt::format("{}\n{} {}\n-1.0\n", image.channels == 3 ? "PF" : "Pf",
                                         image.width, image.height);
  f.write(header.data(), header.size());
  std::vector<std::uint32_t> buf(row);
  for (int y = image.height - 1; y >= 0; --y) {  // bottom row first
    std::memcpy(buf.data(), image.pixels.data() + std::size_t(y) * row, row * sizeof(float));
    if constexpr (std::endian::native == std::endian::big)
      for (auto& v : buf) v = byteswap32(v);
    f.write(buf.data(), row * sizeof(float));
  }
  f.commit();
}

PfmImage readPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open", path));
  std::string magic;
  PfmImage img;
  double scale = 0;
  in >> magic >> img.width >> img.height >> scale;
  if (!in || (magic != "PF" && magic != "Pf") || img.width <= 0 || img.height <= 0 || scale == 0)
    throw Error(fmt::format("{}: not a PFM file", path));
  in.get();  // the single whitespace before the data
  img.channels = magic == "PF" ? 3 : 1;
  const std::size_t row = std::size_t(img.width) * img.channels;
  img.pixels.resize(row * std::size_t(img.height));
  const bool little = scale < 0;
  std::vector<std::uint32_t> buf(row);
  for (int y = img.height - 1; y >= 0; --y) {
    in.read(reinterpret_cast<char*>(buf.data()), std::streamsize(row * sizeof(float)));
    if (!in) throw Error(fmt::format("{}: PFM data truncated", path));
    if (little != (std::endian::native == std::endian::little))
      for (auto& v : buf) v = byteswap32(v);
    std::memcpy(img.pixels.data() + std::size_t(y) * row, buf.data(), row * sizeof(float));
  }
  return img;
}

}  // namespace vs
