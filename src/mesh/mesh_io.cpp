// Mesh files: OFF by hand, everything else through assimp (see mesh.h), in a
// module opened on first use (assimp_module_api.h).
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "assimp_module_api.h"
#include "volsample/core/error.h"
#include "volsample/core/plugin_module.h"
#include "volsample/core/strings.h"
#include "volsample/core/volume.h"
#include "volsample/core/zeroed_buffer.h"
#include "volsample/mesh/mesh.h"

#ifndef VOLSAMPLE_ASSIMP_MODULE_FILE
#define VOLSAMPLE_ASSIMP_MODULE_FILE "libvolsample_assimp.so"
#endif

namespace vs {

Aabb TriangleMesh::bounds() const {
  Aabb b;
  for (const auto& t : triangles)
    for (std::uint32_t i : t) b.expand(vertices[i]);
  return b;
}

namespace {

using Tri = std::array<std::uint32_t, 3>;

// OFF is read here rather than by assimp: assimp 5.2's OFF reader silently
// clamps out-of-range indices and accepts truncated files (and a truncated
// file then trips an assertion in its triangulation step), while the files are
// simple enough to check completely: the header's counts must be met.
void readOff(std::string_view text, const std::string& name, std::vector<Vec3>& verts,
             std::vector<Tri>& tris) {
  std::size_t pos = 0, lineNo = 0;
  std::string_view line;
  // The next line that is not empty or a comment, split into numbers.
  auto nextLine = [&]() -> bool {
    while (pos < text.size()) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      line = std::string_view(text).substr(pos, end - pos);
      pos = end + 1;
      ++lineNo;
      if (auto h = line.find('#'); h != std::string_view::npos) line = line.substr(0, h);
      if (line.find_first_not_of(" \t\r") != std::string_view::npos) return true;
    }
    return false;
  };
  auto numbers = [&](std::string_view s, std::vector<double>& out) {
    out.clear();
    const char* p = s.data();
    const char* e = s.data() + s.size();
    while (true) {
      while (p < e && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
      if (p >= e) break;
      double v;
      auto [q, ec] = std::from_chars(p, e, v);
      if (ec != std::errc() && ec != std::errc::result_out_of_range)
        throw Error(fmt::format("{}: line {}: not a number: '{}'", name, lineNo,
                                std::string(p, std::min<std::size_t>(e - p, 20))));
      out.push_back(v);
      p = q;
    }
  };
  if (!nextLine()) throw Error(fmt::format("{}: empty file", name));
  std::string_view head = line.substr(line.find_first_not_of(" \t"));
  if (head.substr(0, 3) != "OFF")
    throw Error(fmt::format("{}: not an OFF file (first line does not start with OFF)", name));
  std::vector<double> nums;
  numbers(head.substr(3), nums);
  if (nums.empty()) {
    if (!nextLine()) throw Error(fmt::format("{}: truncated: no vertex/face counts", name));
    numbers(line, nums);
  }
  if (nums.size() < 2 || nums[0] < 0 || nums[1] < 0 || nums[0] != std::floor(nums[0]) ||
      nums[1] != std::floor(nums[1]) || nums[0] > 4e9 || nums[1] > 4e9)
    throw Error(fmt::format("{}: line {}: bad vertex/face counts", name, lineNo));
  const auto nv = static_cast<std::size_t>(nums[0]), nf = static_cast<std::size_t>(nums[1]);
  // Every vertex line needs at least 6 bytes ("0 0 0\n") and every face 8
  // ("3 0 1 2\n"): a header promising far more than the file can hold is
  // refused before anything is reserved for it (a small shortfall is reported
  // as truncation below, at the line where the data runs out).
  const double need = 6.0 * double(nv) + 8.0 * double(nf) - 1.0;
  const double left = double(text.size() - std::min(pos, text.size()));
  if (need > left && need > double(1 << 20))
    throw Error(
        fmt::format("{}: line {}: the header promises {} vertices and {} faces, which need "
                    "at least {:.0f} bytes, but only {} bytes follow",
                    name, lineNo, nv, nf, need, text.size() - std::min(pos, text.size())));
  verts.reserve(std::min(nv, text.size() / 6 + 1));
  for (std::size_t i = 0; i < nv; ++i) {
    if (!nextLine())
      throw Error(
          fmt::format("{}: truncated: the header promises {} vertices, found {}", name, nv, i));
    numbers(line, nums);
    if (nums.size() < 3)
      throw Error(fmt::format("{}: line {}: vertex {} needs 3 coordinates", name, lineNo, i));
    verts.emplace_back(nums[0], nums[1], nums[2]);
  }
  tris.reserve(std::min(nf, text.size() / 8 + 1));
  std::vector<std::uint32_t> idx;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!nextLine())
      throw Error(
          fmt::format("{}: truncated: the header promises {} faces, found {}", name, nf, f));
    numbers(line, nums);
    const double k = nums.empty() ? 0 : nums[0];
    if (k < 3 || k != std::floor(k) || nums.size() < 1 + static_cast<std::size_t>(k))
      throw Error(
          fmt::format("{}: line {}: face {} is not a list of 3 or more indices", name, lineNo, f));
    const auto n = static_cast<std::size_t>(k);
    idx.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      const double v = nums[1 + j];
      if (v < 0 || v >= double(nv) || v != std::floor(v))
        throw Error(fmt::format("{}: line {}: face {} has vertex index {} (the file has {})", name,
                                lineNo, f, v, nv));
      idx[j] = static_cast<std::uint32_t>(v);
    }
    for (std::size_t j = 1; j + 1 < n; ++j) tris.push_back({idx[0], idx[j], idx[j + 1]});
  }
}

// A PLY header is checked here before assimp sees the file: assimp 5.2 loops
// forever on some malformed headers and trusts element counts (a header
// promising 10^9 vertices costs the allocation before the data runs out).
// Every header line must be one PLY defines, and the counts must fit in the
// bytes that follow: at least 2 per ASCII value ("0 "), the type's size per
// binary one, and a list's count alone.
void checkPlyHeader(std::ifstream& in, std::uintmax_t fileSize, const std::string& name) {
  static const std::unordered_map<std::string, int> kSizes = {
      {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  auto bad = [&](int lineNo, const std::string& what) -> void {
    throw Error(fmt::format("{}: line {}: {}", name, lineNo, what));
  };
  in.seekg(0);
  std::string line;
  bool ascii = false, ended = false;
  double need = 0.0;  // bytes the elements need at least
  double count = -1;  // of the current element
  double perItem = 0.0;
  std::size_t headerBytes = 0;
  for (int lineNo = 1; !ended && std::getline(in, line); ++lineNo) {
    headerBytes += line.size() + 1;
    if (headerBytes > (1u << 16)) bad(lineNo, "the PLY header is longer than 64 KiB");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string x; words >> x;) w.push_back(x);
    if (lineNo == 1) {
      if (w.size() != 1 || w[0] != "ply") bad(1, "not a PLY file (the first line is not 'ply')");
      continue;
    }
    if (w.empty()) bad(lineNo, "empty line in the PLY header");
    const std::string& key = w[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (w.size() != 3 || w[2] != "1.0" ||
          (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian"))
        bad(lineNo, fmt::format("unknown PLY format '{}'", line));
      ascii = w[1] == "ascii";
    } else if (key == "element") {
      char* end = nullptr;
      const double n = w.size() == 3 ? std::strtod(w[2].c_str(), &end) : -1.0;
      if (w.size() != 3 || !end || *end || !(n >= 0) || n != std::floor(n) || n > 4294967295.0)
        bad(lineNo, fmt::format("bad element line '{}'", line));
      need += count * perItem * (count > 0);
      count = n, perItem = 0.0;
    } else if (key == "property") {
      if (count < 0) bad(lineNo, "a property before any element");
      const bool list = w.size() == 5 && w[1] == "list";
      if (!(w.size() == 3 || list) || !kSizes.count(w[list ? 2 : 1]) ||
          (list && !kSizes.count(w[3])))
        bad(lineNo, fmt::format("bad property line '{}'", line));
      perItem += ascii ? 2.0 : double(kSizes.at(w[list ? 2 : 1]));
    } else if (key == "end_header") {
      if (w.size() != 1) bad(lineNo, "junk after end_header");
      ended = true;
    } else {
      bad(lineNo, fmt::format("not a PLY header line: '{}'", line.substr(0, 40)));
    }
  }
  if (!ended) throw Error(fmt::format("{}: truncated PLY header (no end_header)", name));
  need += count * perItem * (count > 0);
  if (ascii) need -= 1.0;  // the last value needs no separator
  const double left = double(fileSize) - double(headerBytes);
  if (need > left)
    throw Error(
        fmt::format("{}: the PLY header promises elements that need at least {:.0f} bytes, "
                    "but only {:.0f} bytes follow it",
                    name, need, std::max(0.0, left)));
  in.clear();
}

const assimp_module::Api& assimpModule() {
  static const LazyPluginModule<assimp_module::Api> module(
      {"mesh formats other than OFF (assimp)", VOLSAMPLE_ASSIMP_MODULE_FILE,
       "VOLSAMPLE_ASSIMP_MODULE", VOLSAMPLE_ASSIMP_ENTRY_NAME, "the assimp module"},
      [](const assimp_module::Api& a) {
        return a.abiVersion == assimp_module::kAbiVersion && a.sizeofVec3 == sizeof(Vec3);
      });
  return module.get();
}

}  // namespace

TriangleMesh cleanMesh(std::vector<Vec3> vertices, const std::vector<Tri>& triangles,
                       const std::string& source, MeshReport* report) {
  // The working set of joining, cleaning and the MeshShape built from the
  // result (BVH, adjacency) is about 96 bytes per vertex and 160 per triangle:
  // refuse an absurd mesh before the work starts.
  checkAllocation(96 * std::uint64_t(vertices.size()) + 160 * std::uint64_t(triangles.size()),
                  fmt::format("{}: a mesh of {} vertices and {} triangles", source, vertices.size(),
                              triangles.size()));
  MeshReport rep;
  rep.inputVertices = vertices.size();
  rep.inputTriangles = triangles.size();
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (!allFinite(vertices[i]))
      throw Error(fmt::format("{}: vertex {} has a non-finite coordinate ({}, {}, {})", source, i,
                              vertices[i].x, vertices[i].y, vertices[i].z));
  // Join vertices at bitwise identical positions (-0 and +0 alike), keeping
  // the first index of each: files that store a corner once per triangle
  // (STL, unindexed glTF) then share edges. Both this and the duplicate test
  // below use open-addressing tables (a slot holds an index + 1, 0 = empty).
  auto mix = [](std::uint64_t a, std::uint64_t b, std::uint64_t c) {
    std::uint64_t h =
        (a * 0x9E3779B97F4A7C15ull) ^ (b * 0xC2B2AE3D27D4EB4Full) ^ (c * 0x165667B19E3779F9ull);
    h ^= h >> 32;  // the table takes the low bits: mix the high ones in
    h *= 0xD6E8FEB86659FD93ull;
    return h ^ (h >> 32);
  };
  auto tableFor = [](std::size_t n) {
    std::size_t size = 16;
    while (size < 2 * n) size *= 2;
    return std::vector<std::uint32_t>(size, 0);
  };
  TriangleMesh mesh;
  std::vector<std::uint32_t> remap(vertices.size());
  {
    std::vector<std::uint32_t> slots = tableFor(vertices.size());
    const std::size_t mask = slots.size() - 1;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const Vec3 v = vertices[i] + Vec3(0.0);  // -0 + 0 = +0
      std::uint64_t b[3];
      std::memcpy(&b[0], &v.x, 8), std::memcpy(&b[1], &v.y, 8), std::memcpy(&b[2], &v.z, 8);
      std::size_t at = mix(b[0], b[1], b[2]) & mask;
      while (slots[at] != 0 && mesh.vertices[slots[at] - 1] != v) at = (at + 1) & mask;
      if (slots[at] == 0) {
        mesh.vertices.push_back(v);
        slots[at] = static_cast<std::uint32_t>(mesh.vertices.size());
      }
      remap[i] = slots[at] - 1;
    }
  }
  rep.joinedVertices = vertices.size() - mesh.vertices.size();
  mesh.triangles.reserve(triangles.size());
  std::vector<std::uint32_t> corners = tableFor(triangles.size());  // kept triangles, by corner set
  const std::size_t cmask = corners.size() - 1;
  for (const Tri& t : triangles) {
    for (std::uint32_t i : t)
      if (i >= vertices.size())
        throw Error(fmt::format("{}: triangle index {} out of range ({} vertices)", source, i,
                                vertices.size()));
    const Tri r{remap[t[0]], remap[t[1]], remap[t[2]]};
    // Degenerate: a repeated corner, or an area that vanishes relative to the
    // edge lengths (collinear corners).
    const Vec3 &a = mesh.vertices[r[0]], &b = mesh.vertices[r[1]], &c = mesh.vertices[r[2]];
    const double cr = glm::length(glm::cross(b - a, c - a));
    const double e2 = glm::dot(b - a, b - a) + glm::dot(c - b, c - b) + glm::dot(a - c, a - c);
    if (r[0] == r[1] || r[1] == r[2] || r[0] == r[2] || !(cr > 1e-12 * e2)) {
      ++rep.degenerate;
      continue;
    }
    Tri sorted = r;
    std::sort(sorted.begin(), sorted.end());
    std::size_t at = mix(sorted[0], sorted[1], sorted[2]) & cmask;
    bool repeat = false;
    while (corners[at] != 0) {
      Tri o = mesh.triangles[corners[at] - 1];
      std::sort(o.begin(), o.end());
      if (o == sorted) {
        repeat = true;
        break;
      }
      at = (at + 1) & cmask;
    }
    if (repeat) {
      ++rep.duplicate;
      continue;
    }
    mesh.triangles.push_back(r);
    corners[at] = static_cast<std::uint32_t>(mesh.triangles.size());
  }
  if (mesh.triangles.empty())
    throw Error(rep.inputTriangles == 0 ? fmt::format("{}: the mesh has no triangles", source)
                                        : fmt::format("{}: all {} triangles are degenerate", source,
                                                      rep.inputTriangles));
  if (report) *report = rep;
  return mesh;
}

std::vector<std::string> meshWarnings(const std::string& file, const MeshReport& report) {
  std::vector<std::string> out;
  const auto skipped = [&](std::size_t n, const char* what) {
    if (n > 0)
      out.push_back(fmt::format("{}: skipped {} {} triangle{}", file, n, what, n == 1 ? "" : "s"));
  };
  skipped(report.degenerate, "degenerate");
  skipped(report.duplicate, "duplicate");
  return out;
}

TriangleMesh loadMesh(const std::filesystem::path& path, MeshReport* report) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(fmt::format("{}: is a directory, not a mesh file", name));
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw Error(fmt::format("{}: not a regular file", name));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open mesh file", name));
  std::vector<Vec3> verts;
  std::vector<Tri> tris;
  const std::string ext = lower(path.extension().string());
  if (ext == ".off") {
    in.seekg(0, std::ios::end);
    // (Zeroed by the kernel, on huge pages when large: a first touch of each
    // 4 KiB page of a large file's text costs more than parsing it.)
    ZeroedBuffer text(static_cast<std::size_t>(std::max<std::streamoff>(0, in.tellg())));
    const auto chars = reinterpret_cast<char*>(text.data());
    in.seekg(0);
    in.read(chars, static_cast<std::streamsize>(text.size()));
    if (!in) throw Error(fmt::format("{}: read error", name));
    readOff(std::string_view(chars, text.size()), name, verts, tris);
  } else {
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size <= 0) throw Error(fmt::format("{}: empty file", name));
    if (ext == ".ply") checkPlyHeader(in, std::uintmax_t(size), name);
    if (std::string problem = assimpModule().read(name, verts, tris); !problem.empty())
      throw Error(problem);
  }
  return cleanMesh(std::move(verts), tris, name, report);
}

}  // namespace vs
