#include "volsample/io/png.h"

#include <fmt/format.h>
#include <png.h>

#include <cstring>
#include <limits>

#include "volsample/core/error.h"
#include "volsample/io/atomic_file.h"

namespace vs {

namespace {
// libpng's simplified API reports errors through return values and
// image.message, so no setjmp/longjmp crosses C++ frames.
png_uint_32 formatFor(int channels) {
  switch (channels) {
    case 1:
      return PNG_FORMAT_GRAY;
    case 2:
      return PNG_FORMAT_GA;
    case 3:
      return PNG_FORMAT_RGB;
    case 4:
      return PNG_FORMAT_RGBA;
    default:
      return 0;
  }
}
}  // namespace

void writePng(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0)
    throw Error(
        fmt::format("{}: cannot write an empty {}x{} image", path, image.width, image.height));
  if (image.channels < 1 || image.channels > 4)
    throw Error(fmt::format("{}: unsupported channel count {}", path, image.channels));
  if (image.pixels.size() !=
      std::size_t(image.width) * std::size_t(image.height) * std::size_t(image.channels))
    throw Error(fmt::format("{}: pixel buffer has {} bytes, expected {}x{}x{}", path,
                            image.pixels.size(), image.width, image.height, image.channels));

  AtomicFile file(path);
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = png_uint_32(image.width);
  png.height = png_uint_32(image.height);
  png.format = formatFor(image.channels);
  if (!png_image_write_to_stdio(&png, file.file(), 0, image.pixels.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw Error(fmt::format("{}: cannot write PNG: {}", path, message));
  }
  file.commit();
}

Image readPng(const std::string& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    const std::string message = png.message;
    png_image_free(&png);
    throw Error(fmt::format("{}: cannot read PNG: {}", path, message));
  }
  const bool color = (png.format & PNG_FORMAT_FLAG_COLOR) != 0;
  const bool alpha = (png.format & PNG_FORMAT_FLAG_ALPHA) != 0;
  Image image;
  image.channels = (color ? 3 : 1) + (alpha ? 1 : 0);
  png.format = formatFor(image.channels);
  if (png.width > png_uint_32(std::numeric_limits<int>::max() / 4) ||
      png.height > png_uint_32(std::numeric_limits<int>::max() / 4)) {
    png_image_free(&png);
    throw Error(fmt::format("{}: image of {}x{} pixels is too large", path, png.width, png.height));
  }
  image.width = int(png.width);
  image.height = int(png.height);
  image.pixels.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image.pixels.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw Error(fmt::format("{}: cannot read PNG: {}", path, message));
  }
  return image;
}

}  // namespace vs
