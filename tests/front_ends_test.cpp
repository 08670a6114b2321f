// The front ends' shared parts: the scene overrides every command and the
// Python bindings apply (scene/overrides.h), and the static name lists that
// must follow the registries (python/volsample/__init__.pyi's Literal types,
// fuzz/scene.dict) and the CLI's option lists built from them.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/filters/filter.h"
#include "volsample/models/model.h"
#include "volsample/scene/overrides.h"
#include "volsample/scene/scene.h"

namespace vs {
namespace {

namespace fs = std::filesystem;

const char* kScene = R"({
  "grid": {"dims": [8, 8, 8]},
  "filter": {"kernel": "gaussian", "radius": 2.5, "sigma": 1.0},
  "model": "paper", "dtype": "uint16",
  "objects": [{"type": "sphere", "center": [4, 4, 4], "radius": 2}]
})";

TEST(SceneOverrides, UnsetFieldsKeepTheScenesValues) {
  Scene scene = parseScene(kScene, "scene");
  const Scene before = scene;
  applyOverrides(scene, SceneOverrides{});
  EXPECT_EQ(scene.model, before.model);
  EXPECT_EQ(scene.dtype, before.dtype);
  EXPECT_EQ(scene.filter.kernel, before.filter.kernel);
  EXPECT_EQ(scene.filter.radius, before.filter.radius);
  EXPECT_EQ(scene.filter.sigma, before.filter.sigma);
  EXPECT_EQ(scene.grid.dims, before.grid.dims);
  const VoxelizeOptions o = voxelizeOptions(scene, {});
  EXPECT_EQ(o.model, Model::Paper);
  EXPECT_EQ(o.dtype, DType::UInt16);
  EXPECT_EQ(o.filter.kernel, Kernel::Gaussian);
  EXPECT_EQ(o.filter.radius, 2.5);
  EXPECT_EQ(o.filter.sigma, 1.0);
  EXPECT_EQ(o.threads, 0);
}

TEST(SceneOverrides, SetFieldsReplaceTheScenesValues) {
  Scene scene = parseScene(kScene, "scene");
  SceneOverrides o = parseOverrides("point", "float32", "box", 4.0, 1.5);
  o.threads = 3;
  Grid like;
  like.dims = {5, 6, 7};
  like.spacing = Vec3(0.5);
  o.like = ReferenceGrid{like, {{"sform_code", "1"}, {"qform_code", "2"}}};
  // voxelizeOptions applies them to a scene that was not changed ...
  const VoxelizeOptions v = voxelizeOptions(scene, o);
  EXPECT_EQ(v.model, Model::Point);
  EXPECT_EQ(v.dtype, DType::Float32);
  EXPECT_EQ(v.filter.kernel, Kernel::Box);
  EXPECT_EQ(v.filter.radius, 4.0);
  EXPECT_EQ(v.filter.sigma, 1.5);
  EXPECT_EQ(v.threads, 3);
  // ... and applyOverrides to the scene itself, grid and NIfTI codes included.
  applyOverrides(scene, o);
  EXPECT_EQ(scene.model, Model::Point);
  EXPECT_EQ(scene.dtype, DType::Float32);
  EXPECT_EQ(scene.filter.kernel, Kernel::Box);
  EXPECT_EQ(scene.filter.radius, 4.0);
  EXPECT_EQ(scene.filter.sigma, 1.5);
  EXPECT_EQ(scene.grid.dims, like.dims);
  EXPECT_EQ(intOption(scene.outputOptions, "sform_code"), 1);
  EXPECT_EQ(intOption(scene.outputOptions, "qform_code"), 2);
  // The filter alone (a mesh's grid is fitted with it).
  FilterSpec f;
  applyOverrides(f, parseOverrides(std::nullopt, std::nullopt, std::nullopt, 6.0));
  EXPECT_EQ(f.kernel, Kernel::Bartlett);
  EXPECT_EQ(f.radius, 6.0);
}

TEST(SceneOverrides, BadNamesListTheRegistrysNames) {
  try {
    parseOverrides("nearest", std::nullopt, std::nullopt);
    FAIL() << "no error";
  } catch (const Error& e) {
    for (const ModelInfo& m : modelInfos())
      EXPECT_NE(std::string(e.what()).find(m.name), std::string::npos) << e.what();
  }
  try {
    parseOverrides(std::nullopt, std::nullopt, "tent");
    FAIL() << "no error";
  } catch (const Error& e) {
    for (const KernelInfo& k : kernelInfos())
      EXPECT_NE(std::string(e.what()).find(k.name), std::string::npos) << e.what();
  }
}

template <class Infos>
std::set<std::string> namesOf(const Infos& infos) {
  std::set<std::string> out;
  for (const auto& info : infos) out.emplace(info.name);
  return out;
}

std::set<std::string> dtypeNames() {
  std::set<std::string> out;
  for (DType t : {DType::UInt8, DType::UInt16, DType::Float32}) out.emplace(dtypeName(t));
  return out;
}

// The strings of `NAME = Literal["a", "b", ...]` in the stub file.
std::vector<std::string> literalOf(const std::string& pyi, const std::string& name) {
  const std::regex decl(name + R"(\s*=\s*Literal\[([^\]]*)\])");
  std::smatch m;
  if (!std::regex_search(pyi, m, decl)) return {"<no " + name + " in __init__.pyi>"};
  std::vector<std::string> out;
  const std::string items = m[1];
  const std::regex quoted(R"re("([^"]*)")re");
  for (auto it = std::sregex_iterator(items.begin(), items.end(), quoted);
       it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1]);
  return out;
}

std::set<std::string> asSet(const std::vector<std::string>& v) { return {v.begin(), v.end()}; }

// The stub is a static file: its Literal lists must name what the registries hold.
TEST(RegistryLists, PythonStubLiteralsAreTheRegistrysNames) {
  const std::string pyi =
      test::readFile(fs::path(VOLSAMPLE_SOURCE_DIR) / "python/volsample/__init__.pyi");
  const std::vector<std::string> models = literalOf(pyi, "_Model");
  const std::vector<std::string> kernels = literalOf(pyi, "_Kernel");
  const std::vector<std::string> dtypes = literalOf(pyi, "_DType");
  EXPECT_EQ(asSet(models), namesOf(modelInfos()));
  EXPECT_EQ(asSet(kernels), namesOf(kernelInfos()));
  EXPECT_EQ(asSet(dtypes), dtypeNames());
  // No name twice.
  EXPECT_EQ(models.size(), modelInfos().size());
  EXPECT_EQ(kernels.size(), kernelInfos().size());
}

// The scene fuzzer's dictionary holds every value a scene's "model",
// "kernel" and "dtype" take, so the fuzzer reaches every registry entry.
TEST(RegistryLists, FuzzDictionaryHoldsTheRegistrysNames) {
  const std::string dict = test::readFile(fs::path(VOLSAMPLE_SOURCE_DIR) / "fuzz/scene.dict");
  std::set<std::string> tokens;
  const std::regex entry(R"re(^"\\"([^\\]*)\\""\s*$)re", std::regex::multiline);
  for (auto it = std::sregex_iterator(dict.begin(), dict.end(), entry);
       it != std::sregex_iterator(); ++it)
    tokens.insert((*it)[1]);
  ASSERT_GT(tokens.size(), 20u) << "fuzz/scene.dict: no \"\\\"name\\\"\" entries found";
  std::set<std::string> wanted = namesOf(modelInfos());
  for (const std::string& k : namesOf(kernelInfos())) wanted.insert(k);
  for (const std::string& t : dtypeNames()) wanted.insert(t);
  for (const std::string& name : wanted)
    EXPECT_TRUE(tokens.count(name)) << "fuzz/scene.dict lacks \"\\\"" << name << "\\\"\"";
}

// The CLI builds its option lists from the registries: every name is in the
// help of each option that takes one, and accepted.
TEST(RegistryLists, CliOptionListsAreTheRegistrysNames) {
  test::TempDir d;
  for (const std::string command : {"voxelize", "render", "accuracy", "tables"}) {
    SCOPED_TRACE(command);
    const test::CliRun r = test::runCli(d, command + " --help");
    ASSERT_EQ(r.rc, 0) << r.err;
    const auto entry = [&](const std::string& option) {
      const auto p = r.out.find(option);
      if (p == std::string::npos) return std::string();
      const auto next = r.out.find("\n  -", p);
      return r.out.substr(p, next == std::string::npos ? next : next - p);
    };
    for (const KernelInfo& k : kernelInfos())
      EXPECT_NE(entry("--filter").find(k.name), std::string::npos) << r.out;
    if (command == "tables") continue;
    for (const ModelInfo& m : modelInfos())
      EXPECT_NE(entry("--model").find(m.name), std::string::npos) << r.out;
  }
  // A name not in the registry is refused with the list CLI11 gives.
  const test::CliRun bad = test::runCli(d, "tables --filter tent");
  EXPECT_NE(bad.rc, 0);
  for (const KernelInfo& k : kernelInfos()) {
    const test::CliRun ok = test::runCli(d, "tables --filter " + std::string(k.name));
    EXPECT_EQ(ok.rc, 0) << k.name << ": " << ok.err;
  }
}

}  // namespace
}  // namespace vs
