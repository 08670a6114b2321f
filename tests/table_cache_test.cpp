// The on-disk table cache (filters/table_cache.h): a table read back is the
// table built, bit for bit; corrupt, truncated and foreign files are ignored
// and replaced; concurrent writers leave one whole file; an unusable folder
// only means no cache.
#include "volsample/filters/table_cache.h"

#include <gtest/gtest.h>
#include <oneapi/tbb/parallel_for.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "test_support.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/filters/filter.h"
#include "volsample/shapes/shape.h"

namespace vs {
namespace {

using test::TempDir;

// Sets VOLSAMPLE_TABLE_CACHE for one test.
class CacheEnv {
 public:
  explicit CacheEnv(const std::string& value) {
    ::setenv("VOLSAMPLE_TABLE_CACHE", value.c_str(), 1);
  }
  ~CacheEnv() { ::unsetenv("VOLSAMPLE_TABLE_CACHE"); }
};

void expectSameTable(const DensityTable& a, const DensityTable& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.x0(), b.x0());
  EXPECT_EQ(a.x1(), b.x1());
  EXPECT_EQ(a.quadratureError(), b.quadratureError());
  EXPECT_EQ(a.interpolationError(), b.interpolationError());
  EXPECT_EQ(a.maxError(), b.maxError());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.values().data(), b.values().data(), a.values().size() * sizeof(float)),
            0);
  for (double x : {a.x0() - 1.0, a.x0(), 0.37 * a.x0() + 0.63 * a.x1(), a.x1(), a.x1() + 1.0})
    EXPECT_EQ(a(x), b(x)) << x;
}

DensityTable smallTable() {
  return DensityTable("test table", -1.0, 2.0, 65, [](double x, double* e) {
    *e = 1e-9;
    return std::exp(-x * x);
  });
}

TEST(TableCache, EntityTablesReadBackBitForBit) {
  const Filter filter(FilterSpec{});
  std::vector<EntityClass> entities(3);
  entities[0].kind = EntityKind::SolidVertex;  // the box corner
  entities[0].param = 0.0;
  entities[1].kind = EntityKind::PlateEdge;  // a polygon's rim
  entities[1].param = 1.5;
  entities[2].kind = EntityKind::PlateVertex;
  entities[2].param = 1.5;
  entities[2].param2 = kPi / 2;
  std::vector<Eq1Tables::TablePtr> fresh;
  {
    CacheEnv off("off");
    Eq1Tables t(filter);
    for (const EntityClass& e : entities) fresh.push_back(t.entity(e));
  }
  TempDir d;
  CacheEnv on(d.work().string());
  {
    Eq1Tables built(filter);  // builds and stores
    for (std::size_t i = 0; i < entities.size(); ++i)
      expectSameTable(*built.entity(entities[i]), *fresh[i]);
  }
  Eq1Tables loaded(filter);  // reads them back: no integrator is needed
  for (std::size_t i = 0; i < entities.size(); ++i) {
    SCOPED_TRACE(fresh[i]->name());
    expectSameTable(*loaded.entity(entities[i]), *fresh[i]);
  }
  for (const std::string& name : loaded.builtTables()) EXPECT_NE(name, "integrators");
}

TEST(TableCache, CorruptTruncatedAndForeignFilesAreRebuilt) {
  TempDir d;
  const std::filesystem::path dir = d.work();
  const DensityTable want = smallTable();
  table_cache::store(dir, "key a", want);
  table_cache::store(dir, "key b", smallTable().mapped([](double v) { return v / 2; }, "other"));
  const std::filesystem::path file = table_cache::fileFor(dir, "key a");
  const std::string good = test::readFile(file);
  ASSERT_GT(good.size(), 100u);
  DensityTable got;
  ASSERT_TRUE(table_cache::load(dir, "key a", &got));
  expectSameTable(got, want);

  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  const std::string junk(good.size(), 'x');
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"empty", ""},
      {"truncated", good.substr(0, good.size() / 2)},
      {"one byte short", good.substr(0, good.size() - 1)},
      {"flipped byte", flipped},
      {"junk", junk},
      {"another key's file", test::readFile(table_cache::fileFor(dir, "key b"))},
  };
  for (const auto& [what, bytes] : bad) {
    SCOPED_TRACE(what);
    std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
    DensityTable untouched = smallTable().mapped([](double) { return 7.0; }, "untouched");
    EXPECT_FALSE(table_cache::load(dir, "key a", &untouched));
    EXPECT_EQ(untouched.name(), "untouched");
    {
      CacheEnv on(dir.string());
      int builds = 0;
      const auto loadCounted = [&] {
        return table_cache::loadOrBuild("key a", [&] {
          ++builds;
          return smallTable();
        });
      };
      expectSameTable(loadCounted(), want);
      EXPECT_EQ(builds, 1);
      // Rebuilt and stored again: the next process reads it.
      expectSameTable(loadCounted(), want);
      EXPECT_EQ(builds, 1);
    }
  }
}

TEST(TableCache, ConcurrentWritersLeaveOneWholeFile) {
  TempDir d;
  CacheEnv on(d.work().string());
  tbb::parallel_for(0, 32, [&](int) {
    expectSameTable(table_cache::loadOrBuild("shared", smallTable), smallTable());
  });
  DensityTable got;
  EXPECT_TRUE(table_cache::load(d.work(), "shared", &got));
  for (const auto& e : std::filesystem::directory_iterator(d.work() / "tables"))
    EXPECT_EQ(e.path().extension(), ".table") << e.path();  // no temporary left
}

TEST(TableCache, AnUnusableFolderOrNoneIsNoCache) {
  TempDir d;
  std::ofstream(d.work() / "file") << "a file, not a folder";
  for (const std::string& where : {(d.work() / "file").string(), std::string("off")}) {
    CacheEnv env(where);
    int builds = 0;
    for (int i = 0; i < 2; ++i)
      expectSameTable(table_cache::loadOrBuild("k",
                                               [&] {
                                                 ++builds;
                                                 return smallTable();
                                               }),
                      smallTable());
    EXPECT_EQ(builds, 2) << where;
  }
}

}  // namespace
}  // namespace vs
