// Grids from affine matrices (grid.h): the one place a file's index-to-world
// matrix becomes origin, spacing and directions.
#include "volsample/core/grid.h"

#include <fmt/format.h>

#include <cmath>

namespace vs {

std::string gridFromMatrix(const std::array<std::int64_t, 3>& dims,
                           const glm::dmat4& worldFromIndex, Grid& grid, double tolerance) {
  const glm::dmat4& m = worldFromIndex;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r)
      if (!std::isfinite(m[c][r])) return "the index-to-world matrix has a non-finite entry";
  Vec3 col[3], spacing;
  for (int a = 0; a < 3; ++a) {
    col[a] = Vec3(m[a]);
    spacing[a] = glm::length(col[a]);
    if (!(spacing[a] > 0.0)) return fmt::format("axis {} has zero length", a);
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      const double c = glm::dot(col[a], col[b]) / (spacing[a] * spacing[b]);
      if (std::abs(c) > tolerance)
        return fmt::format(
            "axes {} and {} are not perpendicular (cosine {:.3g}): a sheared grid has no "
            "orthonormal directions",
            a, b, c);
    }
  // Exactly orthonormal (Gram-Schmidt from the i axis); headers hold float32,
  // so their columns are orthogonal only to about 1e-7.
  Mat3 d;
  d[0] = col[0] / spacing[0];
  d[1] = col[1] - glm::dot(col[1], d[0]) * d[0];
  d[1] /= glm::length(d[1]);
  d[2] = col[2] - glm::dot(col[2], d[0]) * d[0] - glm::dot(col[2], d[1]) * d[1];
  d[2] /= glm::length(d[2]);
  // Axes within float rounding of the world's are the world's, so such a
  // file's grid is axis-aligned (and a flipped axis exactly -1).
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) {
      const double v = d[c][r];
      if (std::abs(v) < 1e-9) d[c][r] = 0.0;
      if (std::abs(std::abs(v) - 1.0) < 1e-9) d[c][r] = v > 0 ? 1.0 : -1.0;
    }
  grid.dims = dims;
  grid.origin = Vec3(m[3]);
  grid.spacing = spacing;
  grid.directions = d;
  return "";
}

}  // namespace vs
