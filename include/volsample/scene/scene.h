// Scene files (JSON, docs/INTERFACE.md "Scene file"): grid, filter, model, dtype, objects,
// and the renderer's camera/lights/render blocks (kept as JSON for it).
//
// Parsing is strict: unknown keys, wrong types, non-finite numbers, bad sizes
// and degenerate geometry are errors whose message names the file and the
// key's path, e.g. "scene.json: objects[2].radius: must be positive (got -1)".
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/core/volume.h"
#include "volsample/filters/filter.h"
#include "volsample/io/volume_format.h"
#include "volsample/models/density_model.h"
#include "volsample/models/object.h"

namespace vs {

/// What the scene file says of a top-level object beyond its geometry, for the
/// renderer and the CLI: the voxelizer never reads it.
struct SceneObjectInfo {
  nlohmann::json material;  // checked "material" (null when absent), read by the renderer
  /// Non-fatal input problems of the object and its CSG children (e.g.
  /// skipped degenerate mesh triangles), in reading order; the CLI prints them.
  std::vector<std::string> warnings;
};

struct Scene {
  Grid grid;
  FilterSpec filter;
  Model model = Model::Distance;  // the documented default
  DType dtype = DType::UInt8;
  std::vector<Object> objects;
  /// objectInfo[i] belongs to objects[i]; it may be shorter (objects made in
  /// code): info() answers an empty record then.
  std::vector<SceneObjectInfo> objectInfo;
  nlohmann::json camera, lights, render;  // for the renderer; null when absent
  std::filesystem::path file;             // where it was read from ("" for strings)
  /// `"grid": {"like": FILE}`: the write options the reference asks of the
  /// output (a NIfTI scan's sform/qform codes, so the output lies on the scan
  /// in every viewer; io/volume_format.h).
  FormatOptions outputOptions;

  const SceneObjectInfo& info(std::size_t object) const;
  /// Every object's warnings, in order.
  std::vector<std::string> warnings() const;
};

/// Reads and validates a scene file; relative paths inside resolve against its folder.
Scene loadScene(const std::filesystem::path& path);

/// Parses scene JSON text; `sourceName` prefixes error messages and relative
/// file paths ("volume" objects) resolve against `baseDir`. Linear in the
/// text; JSON errors give the line and column.
Scene parseScene(const std::string& text, const std::string& sourceName,
                 const std::filesystem::path& baseDir = {});

/// The same from a JSON value already in memory (e.g. a Python dict converted
/// without text, python/src/py_args.h): the checks and messages of parseScene
/// after its JSON reading.
Scene parseSceneJson(const nlohmann::json& scene, const std::string& sourceName,
                     const std::filesystem::path& baseDir = {});

/// How deep arrays and objects may nest in a scene (docs/RELIABILITY.md):
/// copying and printing a JSON value recurse.
constexpr int kMaxSceneJsonDepth = 200;

}  // namespace vs
