// The scene's "grid" block (scene_grid.h).
#include "scene_grid.h"

#include <fmt/format.h>

#include <cmath>

namespace vs {

namespace {

// ~3.5e13, e.g. 32768^3: tiled runs (volsample.distributed) and sparse .vdb
// output never allocate the whole grid; a dense volume is checked against the
// machine's memory when it is allocated.
constexpr double kMaxGridVoxels = double(1ull << 45);

// An oriented grid's axes: three unit, mutually perpendicular world vectors
// (to 1e-6: what a text file of rounded numbers holds), made exactly
// orthonormal like a file's (grid.h).
Mat3 parseDirections(const JsonAt& n) {
  if (n.arraySize() != 3) n.fail("must be 3 vectors (the i, j and k axes' world directions)");
  glm::dmat4 m(1.0);
  for (int a = 0; a < 3; ++a) {
    const JsonAt d = n.at(a);
    const Vec3 v = d.vec3();
    if (!(std::abs(glm::length(v) - 1.0) < 1e-6))
      d.fail(fmt::format("must be a unit vector (length {:g})", glm::length(v)));
    m[a] = glm::dvec4(v, 0.0);
  }
  Grid g;
  if (const std::string why = gridFromMatrix({1, 1, 1}, m, g, 1e-6); !why.empty())
    n.fail(fmt::format("must be orthonormal: {}", why));
  return g.directions;
}

}  // namespace

Vec3 parseSpacing(const JsonAt& s) {
  if (!s.raw().is_array()) return Vec3(s.positive());
  const Vec3 spacing = s.vec3();
  for (int a = 0; a < 3; ++a)
    if (!(spacing[a] > 0)) s.at(a).fail(fmt::format("must be positive (got {:g})", spacing[a]));
  return spacing;
}

Grid parseGrid(const JsonAt& n) {
  n.requireObject({"dims", "origin", "spacing", "directions"});
  Grid g;
  const JsonAt dims = n.at("dims");
  if (dims.arraySize() != 3) dims.fail("must be an array of 3 integers");
  for (int a = 0; a < 3; ++a) {
    const JsonAt d = dims.at(a);
    const std::int64_t v = d.integer();
    if (v <= 0) d.fail(fmt::format("must be positive (got {})", v));
    if (v > 1 << 16) d.fail(fmt::format("is absurdly large ({} > 65536 voxels)", v));
    g.dims[a] = v;
  }
  if (const double voxels = double(g.dims[0]) * double(g.dims[1]) * double(g.dims[2]);
      voxels > kMaxGridVoxels)
    dims.fail(fmt::format(
        "[{}, {}, {}] is {:.3g} voxels (at least {:.1f} TiB of memory), over the limit of {:.3g}",
        g.dims[0], g.dims[1], g.dims[2], voxels, voxels / double(1ull << 40), kMaxGridVoxels));
  if (n.has("origin")) g.origin = n.at("origin").vec3();
  if (n.has("spacing")) g.spacing = parseSpacing(n.at("spacing"));
  if (n.has("directions")) g.directions = parseDirections(n.at("directions"));
  // The grid's far corner must be a finite world position (e.g. spacing 1e308 is not).
  for (int a = 0; a < 3; ++a) {
    const double far = g.origin[a] + g.spacing[a] * double(g.dims[a] - 1);
    if (!(std::abs(far) < 1e300) || !(g.spacing[a] > 1e-300))
      n.fail(fmt::format("origin + spacing * dims is not a usable world position on axis {}", a));
  }
  return g;
}

}  // namespace vs
