// The crease model on exact distances (render/crease_model.h): a box's edge
// is traced as the two faces' envelope, and past the edge a point reads its
// distance to the edge, not to the nearer face.
#include "../src/render/crease_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "volsample/shapes/box.h"
#include "volsample/shapes/transformed.h"

namespace vs {
namespace {

// The box's rotation: 0.4 rad about an oblique axis.
Mat3 boxRotation() { return rotationFromAxisAngle(Vec3(0.3, 0.5, 0.8), 0.4 * 180.0 / kPi); }

// v = -s of a box (rotated, off the lattice) on a 24^3 grid, padded by 3.
struct BoxField {
  static constexpr int kPad = 3, kN = 24;
  std::int64_t px = kN + 2 * kPad, py = px;
  Box box;
  std::vector<float> v;
  BoxField() : box(Vec3(11.3, 12.6, 11.8), Vec3(5.0, 6.0, 7.0), boxRotation()) {
    v.resize(std::size_t(px * py * px));
    for (std::int64_t k = 0; k < px; ++k)
      for (std::int64_t j = 0; j < py; ++j)
        for (std::int64_t i = 0; i < px; ++i)
          v[std::size_t(i + px * (j + py * k))] = float(-std::clamp(
              box.signedDistance(Vec3(double(i - kPad), double(j - kPad), double(k - kPad))), -2.4,
              2.4));
  }
};

CreaseParams exactParams() {
  CreaseParams p;
  p.fitTol = 0.003, p.refitCurvTol = 0.002;  // what float32 voxels get (reconstruction.cpp)
  p.valid = 2.3;
  return p;
}

TEST(CreaseModel, TracesABoxEdgeAndReadsTheEdgeDistanceBesideIt) {
  const BoxField b;
  const std::int64_t dims[3] = {BoxField::kN, BoxField::kN, BoxField::kN};
  const CreaseModel model(b.v, b.px, b.py, BoxField::kPad, dims, exactParams());
  // Corners (three faces) are left out: the model pairs two faces.
  const Mat3 toBox = glm::transpose(boxRotation());
  auto nearCorner = [&](const Vec3& c) {
    const Vec3 q = toBox * (c - Vec3(11.3, 12.6, 11.8)), h(5.0, 6.0, 7.0);
    int near = 0;
    for (int a = 0; a < 3; ++a) near += std::abs(q[a]) > h[a] - 2.5;
    return near == 3;
  };
  int inside = 0, outside = 0, pastEdge = 0;
  double worstInside = 0.0, worstOutside = 0.0;
  // Points within a voxel of the box's surface; the model answers in its crease cells.
  for (double z = 2.0; z < 22.0; z += 0.37)
    for (double y = 2.0; y < 22.0; y += 0.41)
      for (double x = 2.0; x < 22.0; x += 0.43) {
        const Vec3 c(x, y, z);
        const double s = b.box.signedDistance(c);
        if (std::abs(s) > 0.8 || nearCorner(c)) continue;
        double value;
        Vec3 g;
        if (!model.find(c, &value, &g)) continue;
        const double e = std::abs(value + s);
        if (s <= 0.0) {
          ++inside, worstInside = std::max(worstInside, e);
          continue;
        }
        ++outside, worstOutside = std::max(worstOutside, e);
        // The nearer face's plane alone would read this point 0.1 voxel too close.
        const Vec3 q = toBox * (c - Vec3(11.3, 12.6, 11.8)), h(5.0, 6.0, 7.0);
        const double plane =
            std::max({std::abs(q.x) - h.x, std::abs(q.y) - h.y, std::abs(q.z) - h.z});
        pastEdge += s - plane > 0.1;
      }
  EXPECT_GT(inside, 200);
  EXPECT_GT(outside, 200);
  EXPECT_GT(pastEdge, 20);
  EXPECT_LT(worstInside, 0.03);   // the faces' envelope is the distance inside
  EXPECT_LT(worstOutside, 0.05);  // and past an edge, the distance to it
}

TEST(CreaseModel, PlateFacesAreNoCreases) {
  // A plate 3 voxels thick: its faces meet only at its mid-plane, 1.5 voxels
  // in; away from its rim no cell is a crease cell.
  constexpr int kPad = 3, kN = 24;
  const std::int64_t px = kN + 2 * kPad;
  std::vector<float> v(std::size_t(px * px * px));
  for (std::int64_t k = 0; k < px; ++k)
    for (std::int64_t j = 0; j < px; ++j)
      for (std::int64_t i = 0; i < px; ++i) {
        const double z = double(k - kPad) - 12.2;
        v[std::size_t(i + px * (j + px * k))] = float(std::clamp(1.5 - std::abs(z), -2.4, 2.4));
      }
  const std::int64_t dims[3] = {kN, kN, kN};
  const CreaseModel model(v, px, px, kPad, dims, exactParams());
  int found = 0;
  for (double x = 3.0; x < 21.0; x += 0.5)
    for (double y = 3.0; y < 21.0; y += 0.5)
      for (double z = 9.0; z < 15.5; z += 0.25) {
        double value;
        found += model.find(Vec3(x, y, z), &value, nullptr);
      }
  EXPECT_EQ(found, 0);
}

}  // namespace
}  // namespace vs
