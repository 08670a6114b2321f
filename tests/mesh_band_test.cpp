// The mesh narrow band's kernels against their one-at-a-time forms: the
// scatter's vector path (eight rows per setup, four voxels per instruction)
// and the packet winding numbers must give the same bits, since the outputs
// are promised bit-identical whatever path a build or a CPU takes.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "../src/mesh/band_scatter.h"
#include "test_meshes.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/mesh/triangle_bvh.h"

namespace vs {
namespace {

using mesh_detail::BandPass;
using mesh_detail::SliceBuffers;

SliceBuffers buffersFor(const IndexBox& reach) {
  SliceBuffers b;
  const std::size_t W = std::size_t(reach.size(0)), H = std::size_t(reach.size(1));
  b.d2.assign(W * H, std::numeric_limits<float>::infinity());
  b.tri.assign(W * H, 0);
  b.words = (W + mesh_detail::kChunk * 64 - 1) / (mesh_detail::kChunk * 64);
  b.touched.assign(H * b.words, 0);
  return b;
}

// Triangles of every kind the row setup meets: much smaller than a voxel,
// a few voxels, larger than the reach, slivers, ones parallel to x (the slab
// test without a division) and ones reaching past 1e9 voxels (the scalar
// rounding of the x range).
std::vector<std::array<glm::vec3, 3>> triangleZoo(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  auto at = [&](float lo, float hi) {
    return glm::vec3(lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng));
  };
  std::vector<std::array<glm::vec3, 3>> zoo;
  for (float size : {0.2f, 0.7f, 3.0f, 11.0f, 60.0f})
    for (int i = 0; i < 60; ++i) {
      const glm::vec3 c = at(-4.0f, 44.0f);
      zoo.push_back({c, c + size * (at(0, 1) - 0.5f), c + size * (at(0, 1) - 0.5f)});
    }
  for (int i = 0; i < 40; ++i) {
    const glm::vec3 c = at(0.0f, 40.0f), d = at(-1, 1);
    zoo.push_back({c, c + 20.0f * d, c + 20.0f * d + 0.01f * at(0, 1)});  // sliver
    const glm::vec3 e(30.0f * u(rng), 0.0f, 0.0f);
    zoo.push_back({c, c + e, c + glm::vec3(0.0f, 5.0f * u(rng), 0.0f)});  // n.x = 0
    zoo.push_back({c + glm::vec3(-3e9f, 0, 0), c + glm::vec3(2e9f, 1.5f, 0.5f),
                   c + glm::vec3(0, 0.2f, 2.0f)});  // x beyond 1e9
  }
  return zoo;
}

TEST(MeshBand, VectorScatterEqualsTheOneByOnePathBitForBit) {
  std::mt19937 rng(20261222);
  const auto zoo = triangleZoo(rng);
  // Isotropic voxels (x / 1 skipped) and anisotropic ones (x spacing 1.5).
  for (const Vec3 scale : {Vec3(1.0), Vec3(1.5, 1.0, 1.25)}) {
    BandPass P{};
    P.scale = scale;
    P.rb = 3.0f;
    P.reach = IndexBox{{-2, 1, 0}, {41, 37, 40}};
    // The baseline kernel, the AVX2 one where the CPU has it, and the
    // one-by-one path, on the same slices.
    SliceBuffers sse = buffersFor(P.reach), avx = buffersFor(P.reach), one = buffersFor(P.reach);
    std::size_t written = 0;
    bool avx2 = true;
    for (int k = 0; k < 40; k += 3) {
      for (std::size_t t = 0; t < zoo.size(); ++t) {
        const auto S = mesh_detail::setupTriangle(P, zoo[t][0], zoo[t][1], zoo[t][2]);
        mesh_detail::scatterTriangleSse2(P, S, int(t), k, sse);
        avx2 = mesh_detail::scatterTriangleAvx2(P, S, int(t), k, avx) && avx2;
        mesh_detail::scatterTriangleOneByOne(P, S, int(t), k, one);
      }
      for (const SliceBuffers* v : {&sse, &avx}) {
        if (v == &avx && !avx2) continue;
        SCOPED_TRACE(v == &sse ? "sse2" : "avx2");
        ASSERT_EQ(0, std::memcmp(v->d2.data(), one.d2.data(), one.d2.size() * sizeof(float))) << k;
        ASSERT_EQ(v->tri, one.tri) << k;
        ASSERT_EQ(v->touched, one.touched) << k;
      }
      for (float d : one.d2) written += d < P.rb * P.rb;
      sse = buffersFor(P.reach), avx = buffersFor(P.reach), one = buffersFor(P.reach);
    }
    EXPECT_GT(written, 10000u);  // the zoo reached the band
    if (!avx2) std::printf("[ note     ] no AVX2 here: its kernel was not compared\n");
  }
}

TEST(MeshBand, PacketWindingNumbersAreEachPointsOwnBitForBit) {
  // An open sphere (a cap removed): winding numbers between 0 and 1 near the
  // hole, the far field elsewhere.
  TriangleMesh m = test::sphereMesh(Vec3(10.1, 9.7, 10.3), 6.2, 32, 16);
  m.triangles.erase(m.triangles.begin(), m.triangles.begin() + 40);
  const MeshShape shape(m, MeshSolid::Solid, 0.0);
  const TriangleBvh& tree = shape.bvh();
  const auto& T = shape.triangles();
  const auto& V = shape.vertices();
  // Centroids in leaf order, each leaving its own triangle out, as the
  // enclosure asks; then points off the surface in no order; counts that
  // are not whole packets.
  std::vector<Vec3> points;
  std::vector<int> exclude;
  for (int t : tree.leafOrder()) {
    points.push_back((V[T[t][0]] + V[T[t][1]] + V[T[t][2]]) / 3.0);
    exclude.push_back(t);
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 20.0);
  for (int i = 0; i < 1001; ++i) {
    points.emplace_back(u(rng), u(rng), u(rng));
    exclude.push_back(-1);
  }
  for (std::size_t n : {points.size(), std::size_t(5), std::size_t(17)}) {
    std::vector<double> w(n);
    tree.windings(points.data(), exclude.data(), n, w.data());
    for (std::size_t i = 0; i < n; ++i) {
      const double one = tree.winding(points[i], exclude[i]);
      ASSERT_EQ(0, std::memcmp(&one, &w[i], sizeof(double))) << i << ": " << one << " " << w[i];
    }
  }
  // Inside, outside and through the hole.
  double w[3];
  const Vec3 probe[3] = {Vec3(10.1, 9.7, 10.3), Vec3(30, 30, 30), Vec3(10.1, 9.7, 18.0)};
  const int none[3] = {-1, -1, -1};
  tree.windings(probe, none, 3, w);
  EXPECT_GT(w[0], 0.8);
  EXPECT_LT(std::abs(w[1]), 0.01);
  EXPECT_LT(w[2], w[0]);
}

}  // namespace
}  // namespace vs
