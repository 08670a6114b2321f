#include "volsample/scene/scene.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <set>

#include "scene_grid.h"
#include "volsample/core/error.h"
#include "volsample/core/file_text.h"
#include "volsample/core/json_at.h"
#include "volsample/io/volume_formats.h"
#include "volsample/mesh/mesh_shape.h"
#include "volsample/sampled/sampled_shape.h"
#include "volsample/sampled/volume_object.h"
#include "volsample/scene/object_arrays.h"
#include "volsample/scene/primitives.h"
#include "volsample/shapes/all.h"

namespace vs {

namespace {

using nlohmann::json;

// Every object accepts these besides its own keys.
const std::set<std::string> kCommonKeys = {"type",   "name",      "material", "scale",
                                           "rotate", "translate", "pivot"};

std::set<std::string> withCommon(std::set<std::string> keys) {
  keys.insert(kCommonKeys.begin(), kCommonKeys.end());
  return keys;
}

// Shape constructors and name parsers throw vs::Error without a location; add it.
template <class F>
auto located(const JsonAt& n, F&& make) {
  try {
    return make();
  } catch (const Error& e) {
    n.fail(e.what());
  }
}

// Resource limits (docs/RELIABILITY.md): inputs past them are refused before
// any work, with the number they would need.
constexpr int kMaxCsgDepth = 64;  // csg nodes inside csg nodes

struct ParseContext {
  double defaultThickness;                       // one voxel (smallest spacing)
  std::filesystem::path baseDir = {};            // relative file paths resolve against it
  DatasetCache* datasets = nullptr;              // "volume" objects' data, read once per file
  int csgDepth = 0;                              // csg nodes above this object
  std::vector<std::string>* warnings = nullptr;  // the top-level object's (null: dropped)
};

// Where scale and rotation act when no "pivot" is given.
enum class DefaultPivot {
  BoundsCentre,  // primitives and volumes: a rotated box turns about its own centre
  Origin,        // meshes: about the file's own origin, as in every modelling tool
};

ShapePtr applyTransform(const JsonAt& n, ShapePtr shape,
                        DefaultPivot defaultPivot = DefaultPivot::BoundsCentre) {
  if (!n.has("scale") && !n.has("rotate") && !n.has("translate")) {
    if (n.has("pivot")) n.at("pivot").fail("'pivot' needs 'scale' or 'rotate'");
    return shape;
  }
  // world = pivot + R * (s * (p - pivot)) + translate (DefaultPivot above).
  const Aabb b = shape->bounds();
  const Vec3 pivot = n.has("pivot")                         ? n.at("pivot").vec3()
                     : defaultPivot == DefaultPivot::Origin ? Vec3(0.0)
                                                            : 0.5 * (b.lo + b.hi);
  const double s = n.has("scale") ? n.at("scale").positive() : 1.0;
  Mat3 R(1.0);
  if (n.has("rotate")) {
    const JsonAt r = n.at("rotate");
    if (r.raw().is_array()) {
      R = rotationFromEulerDeg(r.vec3());
    } else {
      r.requireObject({"axis", "angle_deg"});
      const Vec3 axis = r.at("axis").vec3();
      if (glm::length(axis) < 1e-12) r.at("axis").fail("must not be the zero vector");
      R = rotationFromAxisAngle(axis, r.at("angle_deg").number());
    }
  }
  const Vec3 t = n.has("translate") ? n.at("translate").vec3() : Vec3(0.0);
  const Vec3 translation = pivot + t - R * (s * pivot);
  // A box stays a box under a rigid motion and uniform scale: fold the
  // transform into its own centre, extents and axes, which keeps the
  // voxelizer's inlined box kernels (an oriented box is a Box, not a wrapper).
  if (const auto* box = dynamic_cast<const Box*>(shape.get())) {
    const Vec3 centre = R * (s * box->center()) + translation;
    const Vec3 half = s * box->halfExtents();
    const Mat3 axes = R * box->rotation();
    return located(n, [&] {
      return std::static_pointer_cast<const Shape>(std::make_shared<Box>(centre, half, axes));
    });
  }
  return located(n, [&] {
    return std::static_pointer_cast<const Shape>(
        std::make_shared<TransformedShape>(shape, R, translation, s));
  });
}

double thicknessOf(const JsonAt& n, const ParseContext& ctx) {
  return plateThickness(n, PrimitiveContext{ctx.defaultThickness});
}

// A file path; a relative one resolves against the scene's directory.
std::filesystem::path filePath(const JsonAt& f, const ParseContext& ctx) {
  std::filesystem::path file = f.string();
  if (file.is_relative()) file = ctx.baseDir / file;
  return file;
}

Object parseObject(const JsonAt& n, const ParseContext& ctx, json* material = nullptr);

// "window": "auto" | [lo, hi] | {"level", "width"} | {"percentiles": [p0, p1], "ignore_zero"}.
WindowSpec parseWindow(const JsonAt& w) {
  WindowSpec spec;
  if (w.raw().is_string()) {
    if (w.string() != "auto") w.fail("must be \"auto\", [lo, hi] or an object");
    return spec;
  }
  if (w.raw().is_array()) {
    if (w.arraySize() != 2) w.fail("must be [lo, hi]");
    spec.kind = WindowSpec::Kind::Range;
    spec.a = w.at(0).number(), spec.b = w.at(1).number();
    if (!(spec.b > spec.a))
      w.fail(fmt::format("hi must exceed lo (got [{:g}, {:g}])", spec.a, spec.b));
    return spec;
  }
  w.requireObject({"level", "width", "percentiles", "ignore_zero"});
  if (w.has("percentiles")) {
    if (w.has("level") || w.has("width"))
      w.fail("give either level/width or percentiles, not both");
    const JsonAt p = w.at("percentiles");
    if (p.arraySize() != 2) p.fail("must be [p0, p1]");
    spec.kind = WindowSpec::Kind::Percentiles;
    spec.a = p.at(0).number(), spec.b = p.at(1).number();
    if (!(spec.a >= 0 && spec.b <= 100 && spec.a < spec.b))
      p.fail(fmt::format("need 0 <= p0 < p1 <= 100 (got [{:g}, {:g}])", spec.a, spec.b));
    if (w.has("ignore_zero")) {
      const JsonAt z = w.at("ignore_zero");
      if (!z.raw().is_boolean())
        z.fail(fmt::format("must be true or false, got {}", z.raw().type_name()));
      spec.ignoreZero = z.raw().get<bool>();
    }
    return spec;
  }
  if (w.has("ignore_zero")) w.at("ignore_zero").fail("only applies to percentiles");
  spec.kind = WindowSpec::Kind::LevelWidth;
  spec.a = w.at("level").number();
  spec.b = w.at("width").positive();
  return spec;
}

// A "volume" object (docs/SAMPLED.md): the dataset, windowed and placed; the
// common transform keys move it like any object.
void parseVolume(const JsonAt& n, const ParseContext& ctx, Object& obj) {
  n.requireObject(withCommon({"file", "window", "interpolation", "origin", "spacing"}));
  const JsonAt f = n.at("file");
  const std::filesystem::path file = filePath(f, ctx);
  VolumeSpec spec;
  if (n.has("origin")) spec.origin = n.at("origin").vec3();
  if (n.has("spacing")) spec.spacing = parseSpacing(n.at("spacing"));
  if (n.has("interpolation")) {
    const JsonAt i = n.at("interpolation");
    located(i, [&] { return spec.interpolation = parseInterpolation(i.string()); });
  }
  if (n.has("window")) spec.window = parseWindow(n.at("window"));
  const std::shared_ptr<const Dataset> data =
      located(f, [&] { return ctx.datasets->get(file.string()); });
  SampledFieldPtr field =
      located(n.has("window") ? n.at("window") : n, [&] { return makeVolumeField(*data, spec); });
  ShapePtr shape = std::make_shared<SampledShape>(field);
  const ShapePtr moved = applyTransform(n, shape);
  if (const auto* t = dynamic_cast<const TransformedShape*>(moved.get())) {
    // Fold the transform into the placement: world = T * worldFromIndex.
    glm::dmat4 T(1.0);
    const Vec3 o = t->toWorld(Vec3(0.0));
    for (int a = 0; a < 3; ++a) {
      Vec3 e(0.0);
      e[a] = 1.0;
      T[a] = glm::dvec4(t->toWorld(e) - o, 0.0);
    }
    T[3] = glm::dvec4(o, 1.0);
    field = located(n, [&] {
      return std::make_shared<const SampledField>(field->placed(T * field->worldFromIndex()));
    });
    shape = std::make_shared<SampledShape>(field);
  }
  obj.node = SampledLeaf{field};
  obj.shape = shape;
}

// The object named `name` anywhere in the objects (or csg children), and its key path.
const json* findNamed(const json& objects, const std::string& name, const std::string& path,
                      std::string& found) {
  if (!objects.is_array()) return nullptr;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const json& o = objects[i];
    if (!o.is_object()) continue;
    const std::string here = fmt::format("{}[{}]", path, i);
    if (o.contains("name") && o["name"].is_string() && o["name"] == name) {
      found = here;
      return &o;
    }
    if (o.contains("children"))
      if (const json* c = findNamed(o["children"], name, here + ".children", found)) return c;
  }
  return nullptr;
}

// A "mesh" object (docs/MESHES.md). The scene transform is baked into the
// vertices, so distances stay exact and the voxelizer's narrow-band mesh path
// sees the mesh itself; a stand-in with the mesh's bounds lets applyTransform
// work it out. The transform acts about the file's own origin (the contract):
// world = translate + R(rotate) * (scale * v), unless a "pivot" is given.
void parseMesh(const JsonAt& n, const ParseContext& ctx, Object& obj) {
  n.requireObject(withCommon({"file", "solid", "thickness"}));
  const JsonAt f = n.at("file");
  const std::filesystem::path file = filePath(f, ctx);
  MeshSolid mode = MeshSolid::Auto;
  if (n.has("solid")) {
    const JsonAt s = n.at("solid");
    if (s.raw().is_boolean())
      mode = s.raw().get<bool>() ? MeshSolid::Solid : MeshSolid::Shell;
    else if (!(s.raw().is_string() && s.raw().get<std::string>() == "auto"))
      s.fail(fmt::format("must be true, false or \"auto\" (got {})", s.raw().dump()));
  }
  const double thickness = thicknessOf(n, ctx);
  MeshReport report;
  TriangleMesh mesh = located(f, [&] { return loadMesh(file, &report); });
  std::vector<std::string> warnings = meshWarnings(file.string(), report);
  struct StandIn final : Shape {
    Aabb box;
    Aabb bounds() const override { return box; }
    double signedDistance(const Vec3&) const override { return 0.0; }
    std::vector<EntityClass> entityClasses() const override { return {}; }
    EntityHit nearestEntity(const Vec3&) const override { return {}; }
    LocalShape localShape(const Vec3&, double) const override { return {}; }
    void rayIntervals(const Vec3&, const Vec3&, double, IntervalList& out) const override {
      out.clear();
    }
  };
  auto standIn = std::make_shared<StandIn>();
  standIn->box = mesh.bounds();
  const ShapePtr moved = applyTransform(n, standIn, DefaultPivot::Origin);
  if (const auto* t = dynamic_cast<const TransformedShape*>(moved.get()))
    mesh.transform([t](const Vec3& q) { return t->toWorld(q); });
  auto shape =
      located(n, [&] { return std::make_shared<MeshShape>(std::move(mesh), mode, thickness); });
  const MeshAnalysis& a = shape->analysis();
  if (a.flipped > 0 || a.internal > 0)
    warnings.push_back(fmt::format("{}: reoriented {} and dropped {} internal triangles",
                                   file.string(), a.flipped, a.internal));
  if (ctx.warnings) ctx.warnings->insert(ctx.warnings->end(), warnings.begin(), warnings.end());
  obj.shape = shape;
}

// An object's "material", checked (the renderer reads it later).
json parseMaterial(const JsonAt& m) {
  m.requireObject({"color", "ambient", "diffuse", "specular", "shininess", "reflectivity"});
  if (m.has("color")) m.at("color").vec3();
  for (const char* k : {"ambient", "diffuse", "specular", "shininess", "reflectivity"})
    if (m.has(k)) m.at(k).nonNegative();
  return m.raw();
}

// A "csg" node (docs/SCENE.md): the children, and their combined set.
void parseCsg(const JsonAt& n, const ParseContext& ctx, Object& obj) {
  n.requireObject(withCommon({"op", "children", "algebra"}));
  CsgNode node;
  const std::string op = n.at("op").string();
  if (n.has("algebra")) {
    // How the densities combine (docs/SAMPLED.md): min/max or product.
    const JsonAt al = n.at("algebra");
    const std::string name = al.string();
    if (name != "minmax" && name != "product")
      al.fail(fmt::format("unknown algebra '{}' (expected minmax or product)", name));
    node.productMatte = name == "product";
  }
  if (op == "union")
    node.op = CsgOp::Union;
  else if (op == "intersection")
    node.op = CsgOp::Intersection;
  else if (op == "difference")
    node.op = CsgOp::Difference;
  else
    n.at("op").fail(
        fmt::format("unknown op '{}' (expected union, intersection or difference)", op));
  const JsonAt kids = n.at("children");
  const std::size_t count = kids.arraySize();
  if (count < 1 || (node.op != CsgOp::Union && count < 2))
    kids.fail(fmt::format("'{}' needs at least {} children (got {})", op,
                          node.op == CsgOp::Union ? 1 : 2, count));
  if (ctx.csgDepth >= kMaxCsgDepth)
    n.fail(fmt::format("csg nodes are nested more than {} deep", kMaxCsgDepth));
  ParseContext inner = ctx;
  ++inner.csgDepth;
  std::vector<ShapePtr> shapes;
  for (std::size_t i = 0; i < count; ++i) {
    node.children.push_back(parseObject(kids.at(i), inner));
    shapes.push_back(node.children.back().shape);
  }
  const CsgOp csgOp = node.op;
  obj.node = std::move(node);
  obj.shape = located(n, [&] {
    return std::static_pointer_cast<const Shape>(std::make_shared<CsgShape>(csgOp, shapes));
  });
  if (n.has("scale") || n.has("rotate") || n.has("translate"))
    n.fail("a csg node cannot be transformed; transform its children");
}

// The types the scene reads itself, besides the primitives and the arrays.
struct SceneType {
  const char* name;
  void (*parse)(const JsonAt& n, const ParseContext& ctx, Object& obj);
};
const SceneType kSceneTypes[] = {{"mesh", parseMesh}, {"volume", parseVolume}, {"csg", parseCsg}};

// Every valid "type", for the message on an unknown one: the primitives
// (primitives.h), the scene's own types, then the arrays (object_arrays.h).
std::string expectedTypes() {
  std::string list;
  for (const PrimitiveType* t : primitiveTypes()) list += fmt::format("{}, ", t->name);
  for (const SceneType& t : kSceneTypes) list += fmt::format("{}, ", t.name);
  const auto& arrays = objectArrayTypes();
  list += "or the arrays ";
  for (std::size_t i = 0; i < arrays.size(); ++i)
    list += fmt::format("{}{}", i == 0 ? "" : i + 1 == arrays.size() ? " and " : ", ", arrays[i]);
  return list;
}

// A primitive's keys and the common ones, made once (not once per object).
const std::set<std::string>& allowedKeys(const PrimitiveType* type) {
  static const std::map<const PrimitiveType*, std::set<std::string>> keys = [] {
    std::map<const PrimitiveType*, std::set<std::string>> m;
    for (const PrimitiveType* t : primitiveTypes())
      m[t] = withCommon({t->keys.begin(), t->keys.end()});
    return m;
  }();
  return keys.at(type);
}

// One object; `material` receives its checked "material" (a CSG child's is
// checked and dropped: the renderer reads the top-level objects' only).
Object parseObject(const JsonAt& n, const ParseContext& ctx, json* material) {
  if (!n.raw().is_object()) n.fail(fmt::format("must be an object, got {}", n.raw().type_name()));
  Object obj;
  obj.type = n.at("type").string();
  if (n.has("name")) obj.name = n.at("name").string();
  if (n.has("material")) {
    json m = parseMaterial(n.at("material"));
    if (material) *material = std::move(m);
  }
  if (isObjectArrayType(obj.type))
    n.at("type").fail(fmt::format(
        "'{}' stands for many objects and may only appear in the top-level objects list",
        obj.type));
  for (const SceneType& t : kSceneTypes) {
    if (obj.type == t.name) {
      t.parse(n, ctx, obj);
      return obj;
    }
  }
  const PrimitiveType* primitive = findPrimitive(obj.type);
  if (!primitive)
    n.at("type").fail(
        fmt::format("unknown object type '{}' (expected {})", obj.type, expectedTypes()));
  n.requireObject(allowedKeys(primitive));
  obj.shape = applyTransform(n, primitive->parse(n, PrimitiveContext{ctx.defaultThickness}));
  return obj;
}

// One entry of the top-level "objects" list: an array type's objects, which
// share its material, or one object with its record.
void addTopLevelObject(const JsonAt& o, const ParseContext& ctx, const ObjectArrayContext& arrays,
                       std::vector<Object>& objects, std::vector<SceneObjectInfo>& info) {
  const json& raw = o.raw();
  if (raw.is_object()) {
    const auto type = raw.find("type");
    if (type != raw.end() && type->is_string() &&
        isObjectArrayType(type->get_ref<const std::string&>())) {
      const json material = expandObjectArray(o, arrays, objects);
      info.resize(objects.size(), SceneObjectInfo{material, {}});
      return;
    }
  }
  SceneObjectInfo record;
  ParseContext top = ctx;
  top.warnings = &record.warnings;
  objects.push_back(parseObject(o, top, &record.material));
  info.push_back(std::move(record));
}

// The top-level objects, read while the text is parsed (parseJsonText's
// stream): each object's JSON becomes an Object and is dropped, so the list's
// DOM is never held whole (building it went mostly into faulting in its fresh
// pages, 0.16 s for 10^5 spheres). Only for a plain "grid" given
// before "objects" (the objects need its voxel size); else the DOM keeps the
// list. The first object error is kept and raised where the scene's checks
// reach "objects", so errors come in the order the DOM path gives them.
struct ObjectStream {
  std::filesystem::path baseDir;
  std::size_t reserve = 0;  // objects to make room for: the text's most (untouched pages are free)
  DatasetCache datasets;
  ParseContext ctx{1.0};
  ObjectArrayContext arrays;
  bool active = false;
  std::exception_ptr error;
  std::vector<Object> objects;
  std::vector<SceneObjectInfo> info;

  bool begin(const json* root) {
    active = false, error = nullptr;
    objects.clear(), info.clear();
    if (!root) return false;
    const auto g = root->find("grid");
    if (g == root->end() || !g->is_object() || g->contains("from") || g->contains("like"))
      return false;
    try {
      ctx = ParseContext{parseGrid(JsonAt(*g, "grid")).voxelUnit(), baseDir, &datasets};
    } catch (...) {
      return false;  // raised again, in order, by the scene's checks
    }
    arrays = ObjectArrayContext{baseDir, [this](const JsonAt& c) { return parseObject(c, ctx); },
                                parseMaterial};
    objects.reserve(reserve), info.reserve(reserve);
    return active = true;
  }
  void element(json&& o, std::size_t index) {
    if (error) return;
    try {
      addTopLevelObject(JsonAt(o, fmt::format("objects[{}]", index)), ctx, arrays, objects, info);
    } catch (...) {
      error = std::current_exception();
    }
  }
};

Scene buildScene(const json& j, const std::filesystem::path& baseDir, ObjectStream* stream);

}  // namespace

Scene parseScene(const std::string& text, const std::string& sourceName,
                 const std::filesystem::path& baseDir) {
  ObjectStream stream;
  stream.baseDir = baseDir;
  // A listed object takes at least ~40 characters ({"type":"box","min":[0,0,0],"max":[1,1,1]}).
  stream.reserve = text.size() / 40;
  JsonArrayStream objects{"objects", [&](const json* root) { return stream.begin(root); },
                          [&](json&& o, std::size_t i) { stream.element(std::move(o), i); }};
  json j;
  try {
    j = parseJsonText(text, kMaxSceneJsonDepth, &objects);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", sourceName, e.what()));
  }
  try {
    return buildScene(j, baseDir, &stream);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", sourceName, e.what()));
  }
}

Scene parseSceneJson(const json& j, const std::string& sourceName,
                     const std::filesystem::path& baseDir) {
  try {
    return buildScene(j, baseDir, nullptr);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", sourceName, e.what()));
  }
}

namespace {

Scene buildScene(const json& j, const std::filesystem::path& baseDir, ObjectStream* stream) {
  Scene scene;
  const JsonAt root(j, "");
  root.requireObject(
      {"grid", "filter", "model", "dtype", "objects", "camera", "lights", "render", "description"});
  DatasetCache datasets;
  const JsonAt gridNode = root.at("grid");
  if (gridNode.raw().is_object() && gridNode.has("from")) {
    // The dataset's own grid (docs/SAMPLED.md): primitives are voxelized
    // straight onto the scan's lattice, which is then not resampled at all.
    gridNode.requireObject({"from"});
    const JsonAt from = gridNode.at("from");
    const std::string name = from.string();
    std::string vpath;
    const json* vj =
        root.has("objects") ? findNamed(j["objects"], name, "objects", vpath) : nullptr;
    if (!vj || !vj->contains("type") || (*vj)["type"] != "volume")
      from.fail(fmt::format("no \"volume\" object named '{}'", name));
    const Object v = parseObject(JsonAt(*vj, vpath), ParseContext{1.0, baseDir, &datasets});
    // A "volume" object's field is the SampledField parseVolume made.
    const auto g = static_cast<const SampledField*>(v.sampled())->lattice();
    if (!g)
      from.fail(fmt::format(
          "volume '{}' is placed by a sheared affine, so its lattice is no grid; give dims, "
          "origin, spacing and directions instead",
          name));
    scene.grid = *g;
  } else if (gridNode.raw().is_object() && gridNode.has("like")) {
    // Any volume file's grid, without its data (spec: "grid": {"like": FILE}).
    gridNode.requireObject({"like"});
    const JsonAt like = gridNode.at("like");
    const std::string file = (baseDir / like.string()).string();
    const ReferenceGrid ref = located(like, [&] { return readVolumeGrid(file); });
    scene.grid = ref.grid;
    scene.outputOptions = ref.writeOptions;
  } else {
    scene.grid = parseGrid(gridNode);
  }
  if (root.has("filter")) {
    const JsonAt f = root.at("filter");
    f.requireObject({"kernel", "radius", "sigma"});
    if (f.has("kernel")) {
      const JsonAt k = f.at("kernel");
      scene.filter.kernel = located(k, [&] { return parseKernel(k.string()); });
    }
    if (f.has("radius")) scene.filter.radius = f.at("radius").positive();
    if (f.has("sigma")) scene.filter.sigma = f.at("sigma").positive();
    located(f, [&] { Filter check(scene.filter); });
  }
  if (root.has("model")) {
    const JsonAt m = root.at("model");
    scene.model = located(m, [&] { return parseModel(m.string()); });
  }
  if (root.has("dtype")) {
    const JsonAt d = root.at("dtype");
    scene.dtype = located(d, [&] { return parseDType(d.string()); });
  }
  if (root.has("description")) root.at("description").string();
  const ParseContext ctx{scene.grid.voxelUnit(), baseDir, &datasets};
  const JsonAt objs = root.at("objects");
  const std::size_t count = objs.arraySize();
  if (stream && stream->active) {
    // Read while parsing (ObjectStream), with the voxel size of this grid.
    if (stream->ctx.defaultThickness != ctx.defaultThickness)
      root.fail("\"grid\" is given again after \"objects\"");
    if (stream->error) std::rethrow_exception(stream->error);
    scene.objects = std::move(stream->objects);
    scene.objectInfo = std::move(stream->info);
  } else {
    // Array types (spheres, capsules, lattice: object_arrays.h) stand for many objects.
    const ObjectArrayContext arrays{baseDir, [&](const JsonAt& c) { return parseObject(c, ctx); },
                                    parseMaterial};
    scene.objects.reserve(count);
    scene.objectInfo.reserve(count);
    for (std::size_t i = 0; i < count; ++i)
      addTopLevelObject(objs.at(i), ctx, arrays, scene.objects, scene.objectInfo);
  }
  for (const char* k : {"camera", "render"}) {
    if (root.has(k)) {
      const JsonAt c = root.at(k);
      if (!c.raw().is_object()) c.fail("must be an object");
    }
  }
  if (root.has("lights")) root.at("lights").arraySize();
  scene.camera = j.value("camera", json());
  scene.lights = j.value("lights", json());
  scene.render = j.value("render", json());
  return scene;
}

}  // namespace

const SceneObjectInfo& Scene::info(std::size_t object) const {
  static const SceneObjectInfo none;
  return object < objectInfo.size() ? objectInfo[object] : none;
}

std::vector<std::string> Scene::warnings() const {
  std::vector<std::string> all;
  for (const SceneObjectInfo& i : objectInfo)
    all.insert(all.end(), i.warnings.begin(), i.warnings.end());
  return all;
}

Scene loadScene(const std::filesystem::path& path) {
  const std::string text = readFileText(path, "scene file");
  Scene s = parseScene(text, path.string(), path.parent_path());
  s.file = path;
  return s;
}

}  // namespace vs
