// The primitive registry (scene/primitives.h) and the scene's object record:
// dispatch by name, the list of valid types in the error message, the docs'
// table and the fuzz dictionary against the registry, and Object as exactly
// one of a shape leaf, a CSG node or sampled data (models/object.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "volsample/core/error.h"
#include "volsample/scene/object_arrays.h"
#include "volsample/scene/primitives.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/all.h"
#include "volsample/shapes/csg.h"

namespace vs {
namespace {

namespace fs = std::filesystem;

std::string sceneWith(const std::string& objects) {
  return R"({ "grid": { "dims": [16, 16, 16], "origin": [-8, -8, -8] }, "objects": [ )" + objects +
         " ] }";
}

std::string errorOf(const std::string& text) {
  try {
    parseScene(text, "scene.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string readSource(const std::string& relative) {
  std::ifstream in(fs::path(VOLSAMPLE_SOURCE_DIR) / relative, std::ios::binary);
  EXPECT_TRUE(in) << relative;
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(PrimitiveRegistry, NamesAreUniqueAndFound) {
  std::set<std::string> names;
  for (const PrimitiveType* t : primitiveTypes()) {
    EXPECT_TRUE(names.insert(std::string(t->name)).second) << t->name;
    EXPECT_EQ(findPrimitive(t->name), t);
    EXPECT_NE(t->parse, nullptr);
  }
  EXPECT_EQ(names.size(), 9u);
  EXPECT_EQ(findPrimitive("blob"), nullptr);
  EXPECT_EQ(findPrimitive("csg"), nullptr);  // the scene's own types are not primitives
}

TEST(PrimitiveRegistry, EveryExampleParsesThroughTheSceneIntoItsType) {
  for (const PrimitiveType* t : primitiveTypes()) {
    SCOPED_TRACE(std::string(t->name));
    const Scene s = parseScene(sceneWith(std::string(t->example)), "scene.json");
    ASSERT_EQ(s.objects.size(), 1u);
    ASSERT_EQ(s.objectInfo.size(), 1u);
    const Object& o = s.objects[0];
    EXPECT_EQ(o.type, t->name);
    EXPECT_FALSE(o.isCsg());
    EXPECT_EQ(o.sampled(), nullptr);
    ASSERT_NE(o.shape, nullptr);
    const Aabb b = o.shape->bounds();
    EXPECT_TRUE(b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z);
    // The registry's parser is what made the shape: the same example through
    // it alone gives the same solid.
    const nlohmann::json j = nlohmann::json::parse(t->example);
    const ShapePtr direct = t->parse(JsonAt(j, "x"), PrimitiveContext{1.0});
    const Aabb d = direct->bounds();
    EXPECT_EQ(d.lo, b.lo);
    EXPECT_EQ(d.hi, b.hi);
  }
}

TEST(PrimitiveRegistry, EachTypeTakesItsOwnAndTheCommonKeysOnly) {
  for (const PrimitiveType* t : primitiveTypes()) {
    SCOPED_TRACE(std::string(t->name));
    nlohmann::json j = nlohmann::json::parse(t->example);
    j["name"] = "n";
    j["material"] = {{"color", {1, 0, 0}}};
    EXPECT_NO_THROW(parseScene(sceneWith(j.dump()), "scene.json"));
    j["bogus"] = 1;
    const std::string e = errorOf(sceneWith(j.dump()));
    EXPECT_NE(e.find("scene.json: objects[0].bogus: unknown key (allowed here: "),
              std::string::npos)
        << e;
    for (const std::string& k : t->keys) EXPECT_NE(e.find(k), std::string::npos) << k;
  }
}

TEST(PrimitiveRegistry, UnknownTypeListsEveryType) {
  const std::string e = errorOf(sceneWith(R"({ "type": "blob" })"));
  EXPECT_EQ(e,
            "scene.json: objects[0].type: unknown object type 'blob' (expected sphere, box, "
            "cylinder, cone, torus, disk, polygon, segment, polyline, mesh, volume, csg, or the "
            "arrays spheres, capsules and lattice)");
  for (const PrimitiveType* t : primitiveTypes())
    EXPECT_NE(e.find(std::string(t->name) + ","), std::string::npos) << t->name;
  for (const std::string& a : objectArrayTypes()) EXPECT_NE(e.find(a), std::string::npos) << a;
}

TEST(PrimitiveRegistry, DocsAndFuzzDictionaryNameEveryTypeAndKey) {
  const std::string docs = readSource("docs/SCENE.md");
  const std::string dict = readSource("fuzz/scene.dict");
  for (const PrimitiveType* t : primitiveTypes()) {
    const std::string name(t->name);
    EXPECT_NE(docs.find("| `" + name + "` |"), std::string::npos) << "docs/SCENE.md: " << name;
    EXPECT_NE(dict.find("\"\\\"" + name + "\\\"\""), std::string::npos) << "scene.dict: " << name;
    for (const std::string& k : t->keys) {
      EXPECT_NE(docs.find("`" + k + "`"), std::string::npos) << "docs/SCENE.md: " << k;
      EXPECT_NE(dict.find("\"\\\"" + k + "\\\"\""), std::string::npos) << "scene.dict: " << k;
    }
  }
}

TEST(SceneObjects, VariantHoldsExactlyOneKind) {
  Object a;
  a.type = "sphere";
  a.shape = std::make_shared<Sphere>(Vec3(0.0), 1.0);
  EXPECT_FALSE(a.isCsg());
  EXPECT_TRUE(a.children().empty());
  EXPECT_EQ(a.csg(), nullptr);
  EXPECT_EQ(a.sampledField(), nullptr);
  Object b = a;
  b.shape = std::make_shared<Sphere>(Vec3(3.0, 0.0, 0.0), 1.0);

  const Object d = csgObject(CsgOp::Difference, {a, b}, true);
  EXPECT_EQ(d.type, "csg");
  EXPECT_TRUE(d.isCsg());
  EXPECT_EQ(d.op(), CsgOp::Difference);
  EXPECT_TRUE(d.productMatte());
  ASSERT_EQ(d.children().size(), 2u);
  EXPECT_EQ(d.children()[1].shape, b.shape);
  EXPECT_FALSE(containsSampledData(d));

  // Moved, the children move with the node.
  const Object m = movedObject(d, Mat3(1.0), Vec3(10.0, 0.0, 0.0));
  ASSERT_TRUE(m.isCsg());
  EXPECT_EQ(m.op(), CsgOp::Difference);
  EXPECT_TRUE(m.productMatte());
  ASSERT_EQ(m.children().size(), 2u);
  EXPECT_NEAR(m.children()[1].shape->signedDistance(Vec3(13.0, 0.0, 0.0)), -1.0, 1e-12);
  EXPECT_NEAR(m.shape->bounds().lo.x, 9.0, 1e-9);
}

TEST(SceneObjects, InfoHoldsMaterialAndWarningsOfEveryTopLevelObject) {
  const Scene s = parseScene(sceneWith(R"({ "type": "sphere", "center": [0, 0, 0], "radius": 2,
                     "material": { "color": [0, 1, 0] } },
                   { "type": "spheres", "centers": [[1, 1, 1], [2, 2, 2]], "radius": 1,
                     "material": { "diffuse": 0.5 } },
                   { "type": "csg", "op": "union", "children": [
                     { "type": "box", "min": [0, 0, 0], "max": [1, 1, 1],
                       "material": { "color": [1, 0, 0] } } ] })"),
                             "scene.json");
  ASSERT_EQ(s.objects.size(), 4u);
  ASSERT_EQ(s.objectInfo.size(), 4u);
  EXPECT_EQ(s.info(0).material["color"][1], 1);
  EXPECT_EQ(s.info(1).material["diffuse"], 0.5);
  EXPECT_EQ(s.info(2).material["diffuse"], 0.5);
  EXPECT_TRUE(s.info(3).material.is_null());  // a child's material is checked, not kept
  EXPECT_TRUE(s.info(99).material.is_null());
  EXPECT_TRUE(s.warnings().empty());
  EXPECT_NE(errorOf(sceneWith(R"({ "type": "csg", "op": "union", "children": [
                     { "type": "box", "min": [0, 0, 0], "max": [1, 1, 1],
                       "material": { "shine": 1 } } ] })")),
            "");
}

}  // namespace
}  // namespace vs
