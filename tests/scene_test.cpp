// Scene parsing: transforms mean what docs/SCENE.md says.
#include "volsample/scene/scene.h"

#include <gtest/gtest.h>

#include <random>

#include "volsample/core/error.h"
#include "volsample/shapes/all.h"

namespace vs {
namespace {

TEST(SceneTransform, RotatedBoxIsTheTransformedBoxAndStaysABox) {
  const Scene s = parseScene(R"({
    "grid": {"dims": [8, 8, 8]},
    "objects": [{"type": "box", "min": [1, 2, 3], "max": [5, 4, 9],
                 "rotate": [20, 35, -10], "translate": [0.5, -1, 2], "scale": 1.5}]})",
                             "t.json");
  ASSERT_EQ(s.objects.size(), 1u);
  // Folded into the Box itself, so the voxelizer's box kernels apply.
  ASSERT_NE(dynamic_cast<const Box*>(s.objects[0].shape.get()), nullptr);
  // The same set as world = pivot + R (s (p - pivot)) + t about the box centre.
  const Vec3 pivot(3, 3, 6);
  const Mat3 R = rotationFromEulerDeg(Vec3(20, 35, -10));
  const auto box = std::make_shared<Box>(Box::fromMinMax(Vec3(1, 2, 3), Vec3(5, 4, 9)));
  const TransformedShape reference(box, R, pivot + Vec3(0.5, -1, 2) - R * (1.5 * pivot), 1.5);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-6, 14);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p(U(rng), U(rng), U(rng));
    EXPECT_NEAR(s.objects[0].shape->signedDistance(p), reference.signedDistance(p), 1e-9);
  }
}

TEST(SceneTransform, DefaultPivotIsTheBoundsCentre) {
  // A sphere rotated about its own centre does not move.
  const Scene s = parseScene(R"({"grid": {"dims": [4, 4, 4]},
    "objects": [{"type": "sphere", "center": [10, -3, 2], "radius": 2,
                 "rotate": {"axis": [1, 1, 0], "angle_deg": 70}}]})",
                             "t.json");
  EXPECT_NEAR(s.objects[0].shape->signedDistance(Vec3(10, -3, 2)), -2.0, 1e-12);
  EXPECT_NEAR(s.objects[0].shape->signedDistance(Vec3(13, -3, 2)), 1.0, 1e-12);
}

TEST(SceneTransform, PivotWithoutTransformIsAnError) {
  EXPECT_THROW(parseScene(R"({"grid": {"dims": [4, 4, 4]},
    "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "pivot": [0, 0, 0]}]})",
                          "t.json"),
               Error);
}

}  // namespace
}  // namespace vs
