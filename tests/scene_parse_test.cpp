// Reading scene text (scene.h parseScene, core/json_at.h parseJsonText): long
// object lists are read while the text is parsed, with the same objects and
// the same errors, in the same order, as the DOM path (parseSceneJson) gives.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <string>

#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/core/json_at.h"
#include "volsample/scene/scene.h"
#include "volsample/shapes/capsule.h"
#include "volsample/shapes/sphere.h"

namespace vs {
namespace {

#define EXPECT_ERROR_HAS(fn, ...) vs::test::expectError([&] { (void)(fn); }, {__VA_ARGS__})

// n spheres listed as objects, one per line (object i on line i + 3).
std::string listedSpheres(int n, const std::string& before = "", const std::string& after = "") {
  std::string s = "{" + before + "\"grid\": {\"dims\": [64, 64, 64]},\n\"objects\": [\n";
  for (int i = 0; i < n; ++i)
    s += fmt::format("{}{{\"type\": \"sphere\", \"center\": [{}, {}, {}], \"radius\": {}}}\n",
                     i ? "," : "", i % 64, (i / 64) % 64, 0.5 * (i % 7), 1 + i % 3);
  return s + "]" + after + "}";
}

TEST(SceneParse, TenThousandListedObjectsParseAsTheDomPathDoes) {
  const std::string text = listedSpheres(10000);
  const Scene s = parseScene(text, "s.json");
  const Scene d = parseSceneJson(nlohmann::json::parse(text), "s.json");
  ASSERT_EQ(s.objects.size(), 10000u);
  ASSERT_EQ(d.objects.size(), 10000u);
  ASSERT_EQ(s.objectInfo.size(), 10000u);
  for (std::size_t i : {std::size_t(0), std::size_t(4321), std::size_t(9999)}) {
    const auto* a = dynamic_cast<const Sphere*>(s.objects[i].shape.get());
    const auto* b = dynamic_cast<const Sphere*>(d.objects[i].shape.get());
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->center(), b->center());
    EXPECT_EQ(a->radius(), double(1 + i % 3));
    EXPECT_EQ(a->center(), Vec3(double(i % 64), double((i / 64) % 64), 0.5 * double(i % 7)));
  }
}

TEST(SceneParse, ErrorsInLongListsKeepTheirLineAndColumnAndKeyPath) {
  // A syntax error after 10^4 objects: the line and column of the text.
  // nlohmann's own message for the text (the DOM parser's) says where.
  const auto whereOf = [](const std::string& text) {
    try {
      const nlohmann::json j = nlohmann::json::parse(text);
      return std::string(j.is_object() ? "(no error)" : "(not an object)");
    } catch (const nlohmann::json::parse_error& e) {
      const std::string m = e.what();
      const auto at = m.find("line ");
      return m.substr(at, m.find(':', at) - at);
    }
    return std::string("(no error)");
  };
  std::string text = listedSpheres(10000);
  text.insert(text.rfind(']'), ",\n{\"type\": \"sphere\" \"radius\": 1}");
  EXPECT_EQ(whereOf(text).find("line 10004, column "), 0u) << whereOf(text);
  EXPECT_ERROR_HAS(parseScene(text, "s.json"), "s.json: invalid JSON", whereOf(text));
  // An object's own error names its index and key.
  text = listedSpheres(10000);
  text.insert(text.rfind(']'),
              ",\n{\"type\": \"segment\", \"a\": [0, 0, 0], \"b\": [1, 1, 1], \"radius\": -2}");
  EXPECT_ERROR_HAS(parseScene(text, "s.json"), "s.json: objects[10000].radius",
                   "must be positive (got -2)");
  // 1e999 is located too.
  text = listedSpheres(100);
  text.replace(text.find("\"radius\": 2"), 11, "\"radius\": 1e999");
  EXPECT_ERROR_HAS(parseScene(text, "s.json"), "s.json: invalid JSON", "line 4", "1e999");
}

TEST(SceneParse, ObjectErrorsComeAfterTheTextsAndTheTopLevelChecks) {
  const std::string bad = listedSpheres(3).insert(listedSpheres(3).rfind(']'),
                                                  ",{\"type\": \"sphere\", \"radius\": 1}");
  EXPECT_ERROR_HAS(parseScene(bad, "s.json"), "s.json: objects[3]",
                   "missing required key 'center'");
  // A JSON error later in the text wins over an object error before it.
  EXPECT_ERROR_HAS(parseScene(bad.substr(0, bad.size() - 1) + ", }", "s.json"),
                   "s.json: invalid JSON", "line");
  // So do the top-level checks that come before "objects": an unknown key and a bad model.
  EXPECT_ERROR_HAS(parseScene(bad.substr(0, bad.size() - 1) + ", \"colour\": 1}", "s.json"),
                   "s.json: colour: unknown key");
  EXPECT_ERROR_HAS(parseScene(bad.substr(0, bad.size() - 1) + ", \"model\": \"nope\"}", "s.json"),
                   "s.json: model", "nope");
  // Nesting inside a listed object is limited as anywhere else.
  const std::string deep = std::string(300, '[') + std::string(300, ']');
  EXPECT_ERROR_HAS(
      parseScene(listedSpheres(2).insert(listedSpheres(2).rfind(']'), "," + deep), "s.json"),
      "s.json: invalid JSON", "nested more than 200 levels");
  // A grid after the objects, or none: read through the DOM, same results.
  const Scene late = parseScene(
      R"({"objects": [{"type": "segment", "a": [1, 1, 1], "b": [5, 5, 5], "radius": 1}],
          "grid": {"dims": [8, 8, 8]}})",
      "s.json");
  ASSERT_EQ(late.objects.size(), 1u);
  EXPECT_NE(dynamic_cast<const Capsule*>(late.objects[0].shape.get()), nullptr);
  EXPECT_ERROR_HAS(parseScene(R"({"objects": [5]})", "s.json"),
                   "s.json: ", "missing required key 'grid'");
  EXPECT_ERROR_HAS(parseScene(R"({"grid": {"dims": [8, 8, 8]}, "objects": [5]})", "s.json"),
                   "s.json: objects[0]: must be an object");
  // A duplicate "objects": the last one counts, as in the DOM.
  const Scene twice = parseScene(
      R"({"grid": {"dims": [8, 8, 8]}, "objects": [5, 6],
          "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}]})",
      "s.json");
  EXPECT_EQ(twice.objects.size(), 1u);
  EXPECT_ERROR_HAS(
      parseScene(R"({"grid": {"dims": [8, 8, 8]}, "objects": [], "objects": 3})", "s.json"),
      "s.json: objects: must be an array");
}

TEST(SceneParse, StreamedArraysAreHandedOverInOrder) {
  std::vector<std::string> seen;
  int begins = 0;
  JsonArrayStream stream{"items",
                         [&](const nlohmann::json* root) {
                           ++begins;
                           return root && root->contains("first");
                         },
                         [&](nlohmann::json&& e, std::size_t i) {
                           seen.push_back(fmt::format("{}:{}", i, e.dump()));
                         }};
  const nlohmann::json j = parseJsonText(
      R"({"first": 1, "items": [1, [2, {"a": 3}], {"b": []}, null], "x": {"items": [7]}})", 200,
      &stream);
  EXPECT_EQ(begins, 1);
  EXPECT_EQ(seen, (std::vector<std::string>{"0:1", "1:[2,{\"a\":3}]", "2:{\"b\":[]}", "3:null"}));
  EXPECT_EQ(j.dump(), R"({"first":1,"items":[],"x":{"items":[7]}})");
  // Declined: the DOM keeps the array.
  seen.clear();
  EXPECT_EQ(parseJsonText(R"({"items": [1, 2]})", 200, &stream).dump(), R"({"items":[1,2]})");
  EXPECT_TRUE(seen.empty());
}

}  // namespace
}  // namespace vs
