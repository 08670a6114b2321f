// OME-Zarr 0.4 groups (io/ome_zarr.h): the level grids, the group metadata
// (`multiscales`), the level sinks over io/zarr.h's arrays, and the reader.
#include "volsample/io/ome_zarr.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "volsample/core/error.h"
#include "volsample/core/file_text.h"

namespace vs {

namespace fs = std::filesystem;
using nlohmann::json;

Grid omeZarrLevelGrid(const Grid& grid, int level) {
  Grid g = grid;
  const double f = std::ldexp(1.0, level);
  const std::int64_t step = std::int64_t(1) << level;
  for (int a = 0; a < 3; ++a) {
    g.dims[a] = (grid.dims[a] + step - 1) / step;
    g.spacing[a] = f * grid.spacing[a];
    g.origin[a] = grid.origin[a] + (f - 1.0) * grid.spacing[a] / 2.0;
  }
  return g;
}

void checkOmeZarrGrid(const Grid& grid, const std::string& path) {
  if (!grid.axisAligned())
    throw Error(
        fmt::format("{}: OME-Zarr 0.4 cannot express an oriented grid (its axes are not "
                    "the world's); write .zarr, .nrrd or .nii instead",
                    path));
}

namespace {

json zyx(const Vec3& v) { return json::array({v.z, v.y, v.x}); }

// Feeds a whole volume through a sink, one slab per chunk row.
void feed(const Volume& v, VoxelSink& sink) {
  const Grid& g = v.grid();
  sink.begin(g, g.box(), v.dtype(), v.metadata());
  const std::int64_t depth = sink.slabDepth() > 0 ? sink.slabDepth() : g.dims[2];
  const std::size_t plane = std::size_t(g.dims[0] * g.dims[1]) * dtypeSize(v.dtype());
  for (std::int64_t z = 0; z < g.dims[2]; z += depth) {
    IndexBox box = g.box();
    box.lo[2] = z;
    box.hi[2] = std::min(g.dims[2], z + depth);
    SlabView s = sink.acquire(box);
    std::memcpy(s.data, v.data() + std::size_t(z) * plane, std::size_t(box.size(2)) * plane);
    sink.commit(s);
  }
  sink.finish();
}

json readJson(const std::string& file, const std::string& path) {
  const std::optional<std::string> text = tryReadFileText(file);
  if (!text) throw Error(fmt::format("{}: not an OME-Zarr group (cannot open {})", path, file));
  try {
    return json::parse(*text);
  } catch (const json::exception& e) {
    throw Error(fmt::format("{}: {} is not valid JSON ({})", path, file, e.what()));
  }
}

struct LevelInfo {
  std::string path;  // the level's array
  Grid grid;
  std::map<std::string, std::string> metadata;
};

LevelInfo levelOf(const std::string& path, int level) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  if (!fs::is_regular_file(p + "/.zgroup"))
    throw Error(fmt::format("{}: not an OME-Zarr group (no .zgroup)", p));
  const json attrs = readJson(p + "/.zattrs", p);
  auto fail = [&](const std::string& why) { throw Error(fmt::format("{}: .zattrs: {}", p, why)); };
  LevelInfo out;
  try {
    const json& ms = attrs.at("multiscales").at(0);
    const json& axes = ms.at("axes");
    if (axes.size() != 3 || axes[0].at("name") != "z" || axes[1].at("name") != "y" ||
        axes[2].at("name") != "x")
      fail("volsample reads multiscales with the axes z, y, x");
    const json& ds = ms.at("datasets");
    if (level < 0 || std::size_t(level) >= ds.size())
      fail(fmt::format("no level {} (the group has {})", level, ds.size()));
    const json& d = ds.at(std::size_t(level));
    out.path = p + "/" + d.at("path").get<std::string>();
    Vec3 scale(1.0), translation(0.0);
    for (const json& t : d.at("coordinateTransformations")) {
      const std::string type = t.at("type");
      if (type == "scale") {
        const auto s = t.at("scale").get<std::vector<double>>();
        if (s.size() != 3) fail("scale must have 3 entries");
        scale = Vec3(s[2], s[1], s[0]);
      } else if (type == "translation") {
        const auto s = t.at("translation").get<std::vector<double>>();
        if (s.size() != 3) fail("translation must have 3 entries");
        translation = Vec3(s[2], s[1], s[0]);
      }
    }
    for (int a = 0; a < 3; ++a)
      if (!(scale[a] > 0) || !std::isfinite(scale[a]) || !std::isfinite(translation[a]))
        fail("scale must be positive and finite, translation finite");
    out.grid.spacing = scale;
    out.grid.origin = translation;
  } catch (const json::exception& e) {
    fail(fmt::format("bad multiscales metadata ({})", e.what()));
  }
  out.grid.dims = readZarrDims(out.path, true);
  if (fs::is_regular_file(out.path + "/.zattrs")) {
    const json la = readJson(out.path + "/.zattrs", out.path);
    if (auto it = la.find("volsample"); it != la.end() && it->is_object())
      for (const auto& [k, v] : it->items())
        out.metadata[k] = v.is_string() ? v.get<std::string>() : v.dump();
  }
  return out;
}

}  // namespace

struct OmeZarrWriter::State {
  State(const std::string& p, int n, ZarrWriteOptions o) : dir(p), path(p), levels(n), options(o) {
    options.zyx = true;
    grids.resize(std::size_t(n));
    metadata.resize(std::size_t(n));
  }
  ZarrDirectory dir;
  std::string path;
  int levels;
  ZarrWriteOptions options;
  std::vector<Grid> grids;
  std::vector<std::map<std::string, std::string>> metadata;
  std::vector<bool> begun;
};

namespace {

// A level's array; records its grid and metadata for the group's .zattrs.
class LevelSink final : public VoxelSink {
 public:
  LevelSink(OmeZarrWriter::State& s, int level) : s_(s), level_(level) {
    array_ = zarrArraySink(s.dir.temporary() + "/" + std::to_string(level), s.options);
  }
  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    checkOmeZarrGrid(grid, s_.path);
    if (region != grid.box())
      throw Error(fmt::format("{}: an OME-Zarr level is the whole grid (no --region)", s_.path));
    s_.grids[std::size_t(level_)] = grid;
    s_.metadata[std::size_t(level_)] = metadata;
    array_->begin(grid, region, dtype, metadata);
  }
  std::int64_t slabDepth() const override { return array_->slabDepth(); }
  SlabView acquire(const IndexBox& box) override { return array_->acquire(box); }
  void commit(const SlabView& slab) override { array_->commit(slab); }
  void finish() override { array_->finish(); }

 private:
  OmeZarrWriter::State& s_;
  int level_;
  std::unique_ptr<VoxelSink> array_;
};

}  // namespace

OmeZarrWriter::OmeZarrWriter(const std::string& path, int levels, ZarrWriteOptions options) {
  if (levels < 1 || levels > 30)
    throw Error(fmt::format("{}: --levels must be 1 to 30 (got {})", path, levels));
  state_ = std::make_unique<State>(path, levels, options);
}

OmeZarrWriter::~OmeZarrWriter() = default;

std::unique_ptr<VoxelSink> OmeZarrWriter::levelSink(int level) {
  if (level < 0 || level >= state_->levels)
    throw Error(fmt::format("{}: no level {}", state_->path, level));
  return std::make_unique<LevelSink>(*state_, level);
}

void OmeZarrWriter::commit() {
  const State& s = *state_;
  json datasets = json::array();
  for (int k = 0; k < s.levels; ++k) {
    const Grid& g = s.grids[std::size_t(k)];
    if (g.dims[0] == 0) throw Error(fmt::format("{}: level {} was not written", s.path, k));
    datasets.push_back(
        {{"path", std::to_string(k)},
         {"coordinateTransformations",
          json::array({{{"type", "scale"}, {"scale", zyx(g.spacing)}},
                       {{"type", "translation"}, {"translation", zyx(g.origin)}}})}});
  }
  json axes = json::array();
  for (const char* a : {"z", "y", "x"}) axes.push_back({{"name", a}, {"type", "space"}});
  const std::string name = fs::path(s.path).filename().string();
  const json attrs{
      {"multiscales", json::array({{{"version", "0.4"},
                                    {"name", name},
                                    {"axes", axes},
                                    {"datasets", datasets},
                                    {"type", "volume sampling (each level voxelized on its grid)"},
                                    {"metadata", {{"method", "volsample"}}}}})},
      {"volsample", json(s.metadata[0])}};
  writeFileAtomically(s.dir.temporary() + "/.zgroup", "{\n    \"zarr_format\": 2\n}\n");
  writeFileAtomically(s.dir.temporary() + "/.zattrs", attrs.dump(4) + "\n");
  state_->dir.commit();
}

namespace {

// One level through the sink interface, committing the group at finish().
class OneLevelSink final : public VoxelSink {
 public:
  OneLevelSink(const std::string& path, const ZarrWriteOptions& o)
      : writer_(path, 1, o), level_(writer_.levelSink(0)) {}
  void begin(const Grid& grid, const IndexBox& region, DType dtype,
             const std::map<std::string, std::string>& metadata) override {
    level_->begin(grid, region, dtype, metadata);
  }
  std::int64_t slabDepth() const override { return level_->slabDepth(); }
  SlabView acquire(const IndexBox& box) override { return level_->acquire(box); }
  void commit(const SlabView& slab) override { level_->commit(slab); }
  void finish() override {
    level_->finish();
    writer_.commit();
  }

 private:
  OmeZarrWriter writer_;
  std::unique_ptr<VoxelSink> level_;
};

}  // namespace

std::unique_ptr<VoxelSink> omeZarrSink(const std::string& path, const ZarrWriteOptions& options) {
  return std::make_unique<OneLevelSink>(path, options);
}

void writeOmeZarr(const Volume& volume, const std::string& path, const ZarrWriteOptions& options) {
  checkOmeZarrGrid(volume.grid(), path);
  OneLevelSink sink(path, options);
  feed(volume, sink);
}

void writeOmeZarrLevels(const std::vector<const Volume*>& levels, const std::string& path,
                        const ZarrWriteOptions& options) {
  if (levels.empty()) throw Error(fmt::format("{}: no levels to write", path));
  const Grid& fine = levels[0]->grid();
  checkOmeZarrGrid(fine, path);
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const Grid want = omeZarrLevelGrid(fine, int(k)), &got = levels[k]->grid();
    bool same = got.dims == want.dims && got.axisAligned();
    for (int a = 0; a < 3; ++a)
      same = same && std::abs(got.spacing[a] - want.spacing[a]) <= 1e-9 * want.spacing[a] &&
             std::abs(got.origin[a] - want.origin[a]) <= 1e-9 * (1 + std::abs(want.origin[a]));
    if (!same)
      throw Error(
          fmt::format("{}: volume {} is not on level {}'s grid (dims ceil(dims / 2^k), "
                      "spacing 2^k h, origin + (2^k - 1) h / 2 of volume 0's)",
                      path, k, k));
  }
  OmeZarrWriter writer(path, int(levels.size()), options);
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const std::unique_ptr<VoxelSink> sink = writer.levelSink(int(k));
    feed(*levels[k], *sink);
  }
  writer.commit();
}

Volume readOmeZarr(const std::string& path, int level) {
  const LevelInfo l = levelOf(path, level);
  return readZarrArrayOn(l.path, true, l.grid, l.metadata);
}

Grid readOmeZarrGrid(const std::string& path, int level) { return levelOf(path, level).grid; }

int omeZarrLevels(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  try {
    return int(readJson(p + "/.zattrs", p).at("multiscales").at(0).at("datasets").size());
  } catch (const json::exception& e) {
    throw Error(fmt::format("{}: .zattrs: bad multiscales metadata ({})", p, e.what()));
  }
}

}  // namespace vs
