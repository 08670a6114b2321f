#include "volsample/io/slice.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "volsample/core/error.h"

namespace vs {

namespace {

// Viridis (van der Walt & Smith, CC0), sampled at t = 0, 0.1, ..., 1 in sRGB
// and interpolated linearly, which is close enough for previews: no Debian
// package offers a perceptual colormap to C++.
constexpr std::array<std::array<float, 3>, 11> kViridis{{
    {0.267004f, 0.004874f, 0.329415f},
    {0.282623f, 0.140926f, 0.457517f},
    {0.253935f, 0.265254f, 0.529983f},
    {0.206756f, 0.371758f, 0.553117f},
    {0.163625f, 0.471133f, 0.558148f},
    {0.127568f, 0.566949f, 0.550556f},
    {0.134692f, 0.658636f, 0.517649f},
    {0.266941f, 0.748751f, 0.440573f},
    {0.477504f, 0.821444f, 0.318195f},
    {0.741388f, 0.873449f, 0.149561f},
    {0.993248f, 0.906157f, 0.143936f},
}};

std::array<std::uint8_t, 3> viridis(double t) {
  const double x = std::clamp(t, 0.0, 1.0) * double(kViridis.size() - 1);
  const std::size_t i = std::min(std::size_t(x), kViridis.size() - 2);
  const double f = x - double(i);
  std::array<std::uint8_t, 3> rgb{};
  for (int c = 0; c < 3; ++c) {
    const double v = kViridis[i][c] * (1.0 - f) + kViridis[i + 1][c] * f;
    rgb[std::size_t(c)] = std::uint8_t(std::lround(255.0 * v));
  }
  return rgb;
}

// Default window: densities map [0, 1]; anything else its own min..max.
std::pair<double, double> defaultWindow(const Volume& v) {
  if (v.dtype() != DType::Float32) return {0.0, 1.0};
  const float* p = v.as<float>();
  const std::size_t n = std::size_t(v.grid().voxelCount());
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(p[i])) continue;
    lo = std::min(lo, p[i]);
    hi = std::max(hi, p[i]);
  }
  if (lo > hi) return {0.0, 1.0};  // all NaN
  if (lo >= 0.f && hi <= 1.f) return {0.0, 1.0};
  return {double(lo), double(hi)};
}

}  // namespace

Image sliceImage(const Volume& volume, const SliceOptions& options) {
  const Grid& g = volume.grid();
  if (options.axis < 0 || options.axis > 2)
    throw Error(fmt::format("slice axis {} is invalid (expected 0, 1 or 2)", options.axis));
  if (volume.byteSize() == 0) throw Error("cannot slice an empty volume");
  const int axis = options.axis;
  const std::int64_t n = g.dims[std::size_t(axis)];
  const std::int64_t index = options.index == -1 ? n / 2 : options.index;
  if (index < 0 || index >= n)
    throw Error(
        fmt::format("slice index {} out of range for axis {} (valid: 0..{}, or -1 for the "
                    "middle)",
                    options.index, "xyz"[axis], n - 1));
  if (options.scale < 1 || options.scale > 64)
    throw Error(fmt::format("slice scale {} is invalid (expected 1..64)", options.scale));

  // In-plane axes: u to the right, v up.
  const int ua = axis == 0 ? 1 : 0;
  const int va = axis == 2 ? 1 : 2;
  const std::int64_t nu = g.dims[std::size_t(ua)], nv = g.dims[std::size_t(va)];
  if (nu * options.scale > 65535 || nv * options.scale > 65535)
    throw Error(fmt::format("slice image of {}x{} pixels is too large", nu * options.scale,
                            nv * options.scale));

  double lo = options.windowLow, hi = options.windowHigh;
  if (std::isnan(lo) || std::isnan(hi)) {
    const auto [dlo, dhi] = defaultWindow(volume);
    if (std::isnan(lo)) lo = dlo;
    if (std::isnan(hi)) hi = dhi;
  }
  const double width = hi - lo;

  Image img;
  img.width = int(nu * options.scale);
  img.height = int(nv * options.scale);
  img.channels = options.colormap ? 3 : 1;
  img.pixels.assign(std::size_t(img.width) * std::size_t(img.height) * std::size_t(img.channels),
                    0);
  for (std::int64_t v = 0; v < nv; ++v) {
    for (std::int64_t u = 0; u < nu; ++u) {
      std::array<std::int64_t, 3> ijk{};
      ijk[std::size_t(axis)] = index;
      ijk[std::size_t(ua)] = u;
      ijk[std::size_t(va)] = v;
      const double value = volume.density(ijk[0], ijk[1], ijk[2]);
      // Constant window (hi == lo): a step at lo.
      double t = width > 0 ? (value - lo) / width : (value > lo ? 1.0 : 0.0);
      if (std::isnan(t)) t = 0.0;
      t = std::clamp(t, 0.0, 1.0);
      std::array<std::uint8_t, 3> px{};
      if (options.colormap)
        px = viridis(t);
      else
        px[0] = std::uint8_t(std::lround(255.0 * t));
      // Row 0 is the top of the image: the largest v.
      const int y0 = int((nv - 1 - v) * options.scale), x0 = int(u * options.scale);
      for (int dy = 0; dy < options.scale; ++dy)
        for (int dx = 0; dx < options.scale; ++dx)
          std::copy_n(px.begin(), img.channels, img.at(x0 + dx, y0 + dy));
    }
  }
  return img;
}

Image sideBySide(const std::vector<Image>& images, int gap) {
  if (images.empty()) throw Error("sideBySide: no images");
  if (gap < 0) throw Error(fmt::format("sideBySide: gap {} must be >= 0", gap));
  Image out;
  bool color = false;
  for (const Image& im : images) {
    if (im.width <= 0 || im.height <= 0 || im.channels < 1 || im.channels > 4 ||
        im.pixels.size() !=
            std::size_t(im.width) * std::size_t(im.height) * std::size_t(im.channels))
      throw Error("sideBySide: invalid input image");
    color = color || im.channels >= 3;
    out.width += im.width;
    out.height = std::max(out.height, im.height);
  }
  out.width += gap * int(images.size() - 1);
  out.channels = color ? 3 : 1;
  out.pixels.assign(std::size_t(out.width) * std::size_t(out.height) * std::size_t(out.channels),
                    0);
  int x0 = 0;
  for (const Image& im : images) {
    const bool imColor = im.channels >= 3;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const std::uint8_t* s = im.at(x, y);
        std::uint8_t* d = out.at(x0 + x, y);
        for (int c = 0; c < out.channels; ++c) d[c] = imColor ? s[c] : s[0];
      }
    x0 += im.width + gap;
  }
  return out;
}

}  // namespace vs
