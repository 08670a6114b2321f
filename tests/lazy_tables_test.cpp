// Lazily built Eq. 1 tables (Eq1Tables builds each table on its first use):
// their values are those of the eager build bit for bit, they do not depend
// on the order or the threads that ask for them, and a scene builds only the
// tables its model reads.
#include <gtest/gtest.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "volsample/core/math.h"
#include "volsample/filters/eq1_integrator.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/filters/filter.h"
#include "voxelizer_support.h"

namespace vs {
namespace {

using voxelizer_test::cubeGrid;
using voxelizer_test::sphereObj;

// FNV-1a over the values' bits.
std::uint64_t bitsHash(const std::vector<float>& values) {
  std::uint64_t h = 1469598103934665603ull;
  for (float f : values) {
    std::uint32_t b;
    std::memcpy(&b, &f, sizeof b);
    for (int i = 0; i < 4; ++i) {
      h ^= (b >> (8 * i)) & 255u;
      h *= 1099511628211ull;
    }
  }
  return h;
}

std::vector<float> quadrantSamples(const Eq1Tables& t) {
  std::vector<float> q;
  for (double a = -3.5; a <= 3.5; a += 0.37)
    for (double b = -3.5; b <= 3.5; b += 0.41) q.push_back(t.quadrant()(a, b));
  return q;
}

EntityClass entityClass(EntityKind kind, double param) {
  EntityClass c;
  c.kind = kind;
  c.param = param;
  return c;
}

// The tables of one kernel (R = 3), by name, as hashes of their values.
std::vector<std::pair<std::string, std::uint64_t>> tableHashes(const Eq1Tables& t) {
  return {
      {"halfSpace", bitsHash(t.halfSpace().values())},
      {"planeMarginal", bitsHash(t.planeMarginal().values())},
      {"radialMass", bitsHash(t.radialMass().values())},
      {"sphere", bitsHash(t.sphere(2.5)->values())},
      {"tube", bitsHash(t.tube(1.5)->values())},
      {"slab", bitsHash(t.slab(1.0)->values())},
      {"quadrant", bitsHash(quadrantSamples(t))},
      {"corner", bitsHash(t.entity(entityClass(EntityKind::SolidVertex, 0.0))->values())},
      {"edge90", bitsHash(t.entity(entityClass(EntityKind::SolidEdge, kPi / 2))->values())},
      {"plateEdge", bitsHash(t.entity(entityClass(EntityKind::PlateEdge, 1.0))->values())},
  };
}

// Recorded from the eager build (every base table in Eq1Tables' constructor,
// commit 03f2202), in tableHashes() order, per kernel in registry order.
const std::uint64_t kEagerHashes[3][10] = {
    {0x1dc4b28a08487d0dull, 0x1953830fa5c03252ull, 0x399d25cc80e04999ull, 0x372d4e45abf599cbull,
     0x22356da169a5495dull, 0x49dac0f496502989ull, 0xdea24d7d97515528ull, 0x03e0db6325263882ull,
     0xc62356952ca5cc24ull, 0x26a755c586c4c7cbull},
    {0xddd558826b21c450ull, 0x093715a672479aa9ull, 0x69096dd850237082ull, 0xb6f1f5b99e790873ull,
     0xada731b0de9a55d8ull, 0x679648f46208189eull, 0x890db9cf37b1731dull, 0x2d73d4d290659037ull,
     0xdfd004e87961ba9full, 0x5dafe4a49e21ba85ull},
    {0xb70c94dc2f89fa7aull, 0x1c715b778d3df8a4ull, 0x6e20576a9e3bb10aull, 0x815fc8158361150cull,
     0x92693c0bbbab98ccull, 0x5731f419c263a296ull, 0x0b272d49a2e257e0ull, 0xd042065816746e54ull,
     0x0f57610df6365d2full, 0x666d1955bd52349bull},
};

TEST(LazyTables, ValuesAreTheEagerBuildsBitForBit) {
  const Kernel kernels[] = {Kernel::Bartlett, Kernel::Box, Kernel::Gaussian};
  for (int k = 0; k < 3; ++k) {
    const Eq1Tables t(Filter(FilterSpec{kernels[k], 3.0, 0.0}));
    const auto hashes = tableHashes(t);
    ASSERT_EQ(hashes.size(), 10u);
    for (std::size_t i = 0; i < hashes.size(); ++i)
      EXPECT_EQ(hashes[i].second, kEagerHashes[k][i])
          << kernelName(kernels[k]) << " " << hashes[i].first;
  }
}

TEST(LazyTables, ValuesDoNotDependOnTheOrderTheyAreAskedFor) {
  const Filter f(FilterSpec{Kernel::Bartlett, 2.25, 0.0});
  const Eq1Tables forward(f), backward(f);
  // Forward: base tables first. Backward: the dependants first (the tube and
  // the quadrant build the line marginal, the corner the integrators).
  const std::uint64_t line = bitsHash(forward.lineMarginal().values());
  const std::uint64_t half = bitsHash(forward.halfSpace().values());
  const std::uint64_t corner =
      bitsHash(forward.entity(entityClass(EntityKind::SolidVertex, 0.0))->values());
  const std::uint64_t tube = bitsHash(forward.tube(1.0)->values());
  EXPECT_EQ(bitsHash(backward.tube(1.0)->values()), tube);
  EXPECT_EQ(bitsHash(backward.entity(entityClass(EntityKind::SolidVertex, 0.0))->values()), corner);
  EXPECT_EQ(bitsHash(backward.halfSpace().values()), half);
  EXPECT_EQ(bitsHash(backward.lineMarginal().values()), line);
}

TEST(LazyTables, ConcurrentFirstUsesBuildEachTableOnce) {
  const Eq1Tables t(Filter(FilterSpec{Kernel::Gaussian, 3.0, 0.0}));
  // Every task asks for tables that are built in parallel themselves (nested
  // parallel_for under call_once): no deadlock, one object per table.
  std::vector<const DensityTable*> half(64), line(64);
  std::vector<const DensityTable2D*> quad(64);
  tbb::parallel_for(0, 64, [&](int i) {
    if (i % 3 == 0) quad[i] = &t.quadrant();
    line[i] = &t.lineMarginal();
    half[i] = &t.halfSpace();
    if (i % 3 != 0) quad[i] = &t.quadrant();
  });
  for (int i = 0; i < 64; ++i) {
    EXPECT_EQ(half[i], half[0]);
    EXPECT_EQ(line[i], line[0]);
    EXPECT_EQ(quad[i], quad[0]);
  }
  EXPECT_EQ(bitsHash(t.halfSpace().values()), kEagerHashes[2][0]);
  EXPECT_EQ(bitsHash(quadrantSamples(t)), kEagerHashes[2][6]);
  const auto built = t.builtTables();
  EXPECT_EQ(std::count(built.begin(), built.end(), "half-space"), 1);
  EXPECT_EQ(std::count(built.begin(), built.end(), "line-marginal"), 1);
}

TEST(LazyTables, NothingIsBuiltBeforeItIsAskedFor) {
  const Eq1Tables t(Filter(FilterSpec{}));
  EXPECT_TRUE(t.builtTables().empty());
  t.halfSpace();
  EXPECT_EQ(t.builtTables(), std::vector<std::string>{"half-space"});
}

TEST(LazyTables, TheQuadrantBuildsOnlyTheRowsItReads) {
  const Eq1Tables t(Filter(FilterSpec{Kernel::Bartlett, 2.5, 0.0}));
  const DensityTable2D& q = t.quadrant();
  const int n = q.size();
  EXPECT_EQ(q.rowsBuilt(), 0);
  const double dx = 5.0 / (n - 1);  // nodes -2.5 + dx i
  // At a node the bilinear weights are 0: the value is that sample's, the
  // float of quadrantDirect there, whichever rows were built before.
  const int i = 70, j = 101;
  const float node = q(-2.5 + dx * i, -2.5 + dx * j);
  EXPECT_EQ(q.rowsBuilt(), 2);  // rows j and j + 1
  const float direct = static_cast<float>(t.quadrantDirect(-2.5 + dx * i, -2.5 + dx * j));
  EXPECT_EQ(std::memcmp(&node, &direct, sizeof node), 0);
  q(-2.5 + dx * (i + 0.5), -2.5 + dx * (j + 0.5));  // the same two rows
  EXPECT_EQ(q.rowsBuilt(), 2);
  q(10.0, 10.0);  // clamped: the last two rows
  EXPECT_EQ(q.rowsBuilt(), 4);
  // The error figures cover every sample, so they build the rest.
  EXPECT_LT(q.maxError(), 5e-5);
  EXPECT_EQ(q.rowsBuilt(), n);
  const float again = q(-2.5 + dx * i, -2.5 + dx * j);
  EXPECT_EQ(std::memcmp(&again, &node, sizeof node), 0);
}

TEST(LazyTables, AScenesModelBuildsOnlyTheTablesItReads) {
  // A radius no other test uses, so the process-wide instance is fresh.
  const FilterSpec spec{Kernel::Box, 2.875, 0.0};
  const auto tables = Eq1Tables::forFilter(Filter(spec));
  const Grid g = cubeGrid(8);
  VoxelizeOptions opt;
  opt.filter = spec;
  opt.model = Model::Point;
  voxelize(g, {sphereObj(Vec3(4, 4, 4), 2.5)}, opt);
  EXPECT_TRUE(tables->builtTables().empty());
  opt.model = Model::Distance;
  voxelize(g, {sphereObj(Vec3(4, 4, 4), 2.5)}, opt);
  EXPECT_EQ(tables->builtTables(), std::vector<std::string>{"half-space"});
}

}  // namespace
}  // namespace vs
