#include "volsample/scene/object_arrays.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <set>
#include <unordered_set>

#include "volsample/core/error.h"
#include "volsample/core/file_text.h"
#include "volsample/core/strings.h"
#include "volsample/sampled/atoms.h"
#include "volsample/shapes/capsule.h"
#include "volsample/shapes/sphere.h"

namespace vs {

namespace {

using nlohmann::json;

// A CSV file of rows of `columns` numbers (or `columns - 1` when `optionalLast`
// and a fixed radius is given). A first row that is not numbers is a header.
std::vector<std::vector<double>> readCsv(const std::filesystem::path& file, int columns,
                                         bool lastOptional, const char* what) {
  const std::string text = readFileText(file);
  TextLines lines(text);
  std::string_view line;
  std::vector<std::vector<double>> rows;
  std::vector<double> row;
  bool first = true;
  while (lines.next(line)) {
    if (isBlankLine(line) || line.front() == '#') continue;
    row.clear();
    bool numeric = true;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string_view field = line.substr(
          start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      double v = 0.0;
      if (!parseFiniteNumber(field, v)) numeric = false;
      row.push_back(v);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (first && !numeric) {  // a header
      first = false;
      continue;
    }
    first = false;
    const int n = static_cast<int>(row.size());
    if (!numeric || !(n == columns || (lastOptional && n == columns - 1)))
      throw Error(fmt::format(
          "{}:{}: expected {} numbers ({}), got '{}'", file.string(), lines.number(),
          lastOptional ? fmt::format("{} or {}", columns - 1, columns) : fmt::format("{}", columns),
          what, std::string(line)));
    rows.push_back(row);
  }
  return rows;
}

// A .npy array of float32 or float64, C order, shape (n, c) with c in `widths`.
std::vector<std::vector<double>> readNpy(const std::filesystem::path& file,
                                         const std::vector<int>& widths, const char* what) {
  const std::string data = readFileText(file);
  const std::string name = file.string();
  if (data.size() < 10 || std::memcmp(data.data(), "\x93NUMPY", 6) != 0)
    throw Error(fmt::format("{}: not a .npy file (no \\x93NUMPY magic)", name));
  const int major = static_cast<unsigned char>(data[6]);
  std::size_t headerLen = 0, offset = 0;
  if (major == 1) {
    headerLen = static_cast<unsigned char>(data[8]) | (static_cast<unsigned char>(data[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (data.size() < 12) throw Error(fmt::format("{}: truncated .npy header", name));
    for (int i = 0; i < 4; ++i)
      headerLen |= std::size_t(static_cast<unsigned char>(data[8 + i])) << (8 * i);
    offset = 12;
  } else {
    throw Error(fmt::format("{}: unsupported .npy version {}", name, major));
  }
  if (offset + headerLen > data.size()) throw Error(fmt::format("{}: truncated .npy header", name));
  const std::string header = data.substr(offset, headerLen);
  const auto value = [&](const std::string& key) {
    const std::size_t k = header.find("'" + key + "'");
    if (k == std::string::npos)
      throw Error(fmt::format("{}: .npy header has no '{}': {}", name, key, header));
    return header.substr(header.find(':', k) + 1);
  };
  const std::string descr = value("descr");
  int size = 0;
  if (descr.find("'<f8'") != std::string::npos || descr.find("'float64'") != std::string::npos)
    size = 8;
  else if (descr.find("'<f4'") != std::string::npos)
    size = 4;
  else
    throw Error(
        fmt::format("{}: .npy dtype must be little-endian float32 or float64 ('<f4', "
                    "'<f8'), got {}",
                    name, descr.substr(0, descr.find(','))));
  if (value("fortran_order").find("False") != 0 && value("fortran_order").find(" False") != 0)
    throw Error(fmt::format("{}: .npy array must be in C order (fortran_order False)", name));
  const std::string shape = value("shape");
  long long n = -1, c = -1;
  if (std::sscanf(shape.c_str(), " (%lld, %lld)", &n, &c) != 2 || n < 0 ||
      std::find(widths.begin(), widths.end(), c) == widths.end()) {
    std::string list;
    for (int w : widths) list += (list.empty() ? "" : " or ") + std::to_string(w);
    throw Error(fmt::format("{}: .npy shape must be (n, {}) ({}), got {}", name, list, what,
                            shape.substr(0, shape.find(')') + 1)));
  }
  const std::size_t body = offset + headerLen;
  if (data.size() - body < std::size_t(n) * std::size_t(c) * std::size_t(size))
    throw Error(fmt::format("{}: .npy data is shorter than its shape ({}, {})", name, n, c));
  std::vector<std::vector<double>> rows(static_cast<std::size_t>(n), std::vector<double>(c));
  for (long long r = 0; r < n; ++r)
    for (long long k = 0; k < c; ++k) {
      const char* p =
          data.data() + body + (std::size_t(r) * std::size_t(c) + std::size_t(k)) * size;
      double v;
      if (size == 8) {
        std::memcpy(&v, p, 8);
      } else {
        float f;
        std::memcpy(&f, p, 4);
        v = f;
      }
      if (!std::isfinite(v))
        throw Error(fmt::format("{}: row {}: column {} is not a finite number", name, r, k));
      rows[std::size_t(r)][std::size_t(k)] = v;
    }
  return rows;
}

void addAtom(SphereList& out, const std::string& file, std::size_t row, std::string element,
             const Vec3& p, double radius) {
  const double r = radius > 0.0 ? radius : vanDerWaalsRadius(element);
  if (!(r > 0.0))
    throw Error(
        fmt::format("{}:{}: unknown element '{}' (no van der Waals radius; give "
                    "\"radius\")",
                    file, row, element));
  out.centers.push_back(p);
  out.radii.push_back(r);
  out.elements.push_back(std::move(element));
}

SphereList readXyzSpheres(const std::filesystem::path& file, double radius) {
  SphereList out;
  readXyzAtoms(file.string(), [&](const Atom& a) {
    addAtom(out, file.string(), a.line, a.element, a.position, radius);
  });
  return out;
}

// PDB ATOM/HETATM records (fixed columns): x, y, z in columns 31-54, the
// element in 77-78, else the first letter of the atom name (13-16).
SphereList readPdbSpheres(const std::filesystem::path& file, double radius) {
  const std::string text = readFileText(file), name = file.string();
  TextLines lines(text);
  std::string_view line;
  SphereList out;
  while (lines.next(line)) {
    if (line.substr(0, 4) == "ENDM") break;  // the first model only
    if (line.substr(0, 6) != "ATOM  " && line.substr(0, 6) != "HETATM") continue;
    Vec3 x;
    if (line.size() < 54 || !parseFiniteNumber(line.substr(30, 8), x.x) ||
        !parseFiniteNumber(line.substr(38, 8), x.y) || !parseFiniteNumber(line.substr(46, 8), x.z))
      throw Error(fmt::format("{}:{}: an ATOM/HETATM record needs x, y, z in columns 31-54", name,
                              lines.number()));
    std::string element(line.size() >= 78 ? trim(line.substr(76, 2)) : std::string_view());
    if (element.empty() && line.size() >= 16) {
      const std::string_view atom = trim(line.substr(12, 4));
      for (char c : atom)
        if (std::isalpha(static_cast<unsigned char>(c))) {
          element = std::string(1, c);
          break;
        }
    }
    addAtom(out, name, lines.number(), element, x, radius);
  }
  if (out.centers.empty()) throw Error(fmt::format("{}: no ATOM or HETATM records", name));
  return out;
}

// Fast checks of a large JSON array of points; the error path goes through
// JsonAt so the message names the element.
std::vector<Vec3> pointArray(const JsonAt& n) {
  const std::size_t count = n.arraySize();
  std::vector<Vec3> out(count);
  const json& a = n.raw();
  for (std::size_t i = 0; i < count; ++i) {
    const json& e = a[i];
    if (e.is_array() && e.size() == 3 && e[0].is_number() && e[1].is_number() && e[2].is_number()) {
      out[i] = Vec3(e[0].get<double>(), e[1].get<double>(), e[2].get<double>());
      if (allFinite(out[i])) continue;
    }
    out[i] = n.at(i).vec3();  // throws with the element's path
  }
  return out;
}

std::vector<double> radiusArray(const JsonAt& n, std::size_t count, const std::string& other) {
  const std::size_t have = n.arraySize();
  if (have != count) n.fail(fmt::format("has {} entries but {} has {}", have, other, count));
  std::vector<double> out(count);
  const json& a = n.raw();
  for (std::size_t i = 0; i < count; ++i) {
    if (a[i].is_number()) {
      out[i] = a[i].get<double>();
      if (std::isfinite(out[i]) && out[i] > 0.0) continue;
    }
    out[i] = n.at(i).positive();
  }
  return out;
}

Object makeObject(const std::string& type, ShapePtr shape, const std::string& name) {
  Object o;
  o.type = type;
  o.name = name;
  o.shape = std::move(shape);
  return o;
}

// Row i's radius in a sphere or capsule file: `fixed` when given, else the
// row's column `column`, which must be positive.
double rowRadius(const std::filesystem::path& file, std::size_t i, double fixed,
                 const std::vector<double>& row, std::size_t column) {
  const double rad = fixed > 0.0 ? fixed : row[column];
  if (!(rad > 0.0))
    throw Error(
        fmt::format("{}: row {}: radius must be positive (got {:g})", file.string(), i + 1, rad));
  return rad;
}

// An inline array's radii: "radii" (one per `other` entry) or "radius" for all.
std::vector<double> inlineRadii(const JsonAt& n, std::size_t count, const std::string& other,
                                double fixed, const std::string& each) {
  if (n.has("radii")) {
    if (n.has("radius")) n.fail("give either radius or radii, not both");
    return radiusArray(n.at("radii"), count, other);
  }
  if (!(fixed > 0.0)) n.fail(fmt::format("needs radii (one per {}) or radius", each));
  return std::vector<double>(count, fixed);
}

}  // namespace

const std::vector<std::string>& objectArrayTypes() {
  static const std::vector<std::string> types = {"spheres", "capsules", "lattice"};
  return types;
}

bool isObjectArrayType(const std::string& type) {
  const auto& types = objectArrayTypes();
  return std::find(types.begin(), types.end(), type) != types.end();
}

double vanDerWaalsRadius(const std::string& element) {
  const Element* e = findElement(element);
  return e ? e->vanDerWaalsRadius : 0.0;
}

SphereList readSphereFile(const std::filesystem::path& file, double radius) {
  const std::string ext = lower(file.extension().string());
  if (ext == ".xyz") return readXyzSpheres(file, radius);
  if (ext == ".pdb" || ext == ".ent") return readPdbSpheres(file, radius);
  std::vector<std::vector<double>> rows;
  if (ext == ".csv")
    rows = readCsv(file, 4, radius > 0.0, "x, y, z, radius");
  else if (ext == ".npy")
    rows = readNpy(file, radius > 0.0 ? std::vector<int>{3, 4} : std::vector<int>{4},
                   "x, y, z, radius");
  else
    throw Error(
        fmt::format("{}: unknown sphere file extension '{}' (expected .xyz, .pdb, .csv "
                    "or .npy)",
                    file.string(), ext));
  SphereList out;
  out.centers.reserve(rows.size());
  out.radii.reserve(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    out.centers.emplace_back(r[0], r[1], r[2]);
    out.radii.push_back(rowRadius(file, i, radius, r, 3));
  }
  if (rows.empty()) throw Error(fmt::format("{}: no spheres", file.string()));
  return out;
}

CapsuleList readCapsuleFile(const std::filesystem::path& file, double radius) {
  const std::string ext = lower(file.extension().string());
  std::vector<std::vector<double>> rows;
  if (ext == ".csv")
    rows = readCsv(file, 7, radius > 0.0, "ax, ay, az, bx, by, bz, radius");
  else if (ext == ".npy")
    rows = readNpy(file, radius > 0.0 ? std::vector<int>{6, 7} : std::vector<int>{7},
                   "ax, ay, az, bx, by, bz, radius");
  else
    throw Error(fmt::format("{}: unknown capsule file extension '{}' (expected .csv or .npy)",
                            file.string(), ext));
  CapsuleList out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    out.a.emplace_back(r[0], r[1], r[2]);
    out.b.emplace_back(r[3], r[4], r[5]);
    out.radii.push_back(rowRadius(file, i, radius, r, 6));
  }
  if (rows.empty()) throw Error(fmt::format("{}: no capsules", file.string()));
  return out;
}

std::vector<std::pair<Vec3, Vec3>> latticeStruts(const std::string& cell, const Vec3& origin,
                                                 const Vec3& cellSize,
                                                 const std::array<std::int64_t, 3>& cells) {
  // The unit cell in half-cell units (0..2 per axis), so face centres and the
  // body centre are integer nodes shared exactly between neighbouring cells.
  using Node = std::array<int, 3>;
  std::vector<std::pair<Node, Node>> unit;
  const auto edges = [&] {
    for (int a = 0; a < 3; ++a)
      for (int u = 0; u <= 2; u += 2)
        for (int v = 0; v <= 2; v += 2) {
          Node p{}, q{};
          p[(a + 1) % 3] = q[(a + 1) % 3] = u;
          p[(a + 2) % 3] = q[(a + 2) % 3] = v;
          q[a] = 2;
          unit.push_back({p, q});
        }
  };
  const auto faceCentres = [] {
    std::vector<Node> f;
    for (int a = 0; a < 3; ++a)
      for (int s = 0; s <= 2; s += 2) {
        Node c{1, 1, 1};
        c[a] = s;
        f.push_back(c);
      }
    return f;
  };
  const auto faceDiagonals = [&] {
    // Each face's X: its centre to its four corners.
    for (const Node& c : faceCentres()) {
      int a = 0;
      while (c[a] == 1) ++a;
      for (int u = 0; u <= 2; u += 2)
        for (int v = 0; v <= 2; v += 2) {
          Node q = c;
          q[(a + 1) % 3] = u;
          q[(a + 2) % 3] = v;
          unit.push_back({c, q});
        }
    }
  };
  if (cell == "cubic") {
    edges();
  } else if (cell == "bcc") {
    edges();
    for (int x = 0; x <= 2; x += 2)
      for (int y = 0; y <= 2; y += 2)
        for (int z = 0; z <= 2; z += 2) unit.push_back({Node{1, 1, 1}, Node{x, y, z}});
  } else if (cell == "fcc") {
    faceDiagonals();
  } else if (cell == "octet") {
    faceDiagonals();
    // The octahedron: every two face centres that are not opposite.
    const std::vector<Node> f = faceCentres();
    for (std::size_t i = 0; i < f.size(); ++i)
      for (std::size_t j = i + 1; j < f.size(); ++j)
        if (i / 2 != j / 2) unit.push_back({f[i], f[j]});
  } else {
    throw Error(fmt::format("unknown lattice cell '{}' (expected cubic, bcc, fcc or octet)", cell));
  }
  // Tile, keeping the first copy of each strut that neighbouring cells share.
  const auto key = [](const Node& p) {
    return (std::uint64_t(std::uint32_t(p[0])) << 42) | (std::uint64_t(std::uint32_t(p[1])) << 21) |
           std::uint64_t(std::uint32_t(p[2]));
  };
  struct PairHash {
    std::size_t operator()(const std::pair<std::uint64_t, std::uint64_t>& k) const {
      return std::hash<std::uint64_t>()(k.first * 0x9E3779B97F4A7C15ull ^ k.second);
    }
  };
  std::unordered_set<std::pair<std::uint64_t, std::uint64_t>, PairHash> seen;
  std::vector<std::pair<Vec3, Vec3>> out;
  const auto world = [&](const Node& p) {
    return origin + cellSize * Vec3(0.5 * p[0], 0.5 * p[1], 0.5 * p[2]);
  };
  for (std::int64_t z = 0; z < cells[2]; ++z)
    for (std::int64_t y = 0; y < cells[1]; ++y)
      for (std::int64_t x = 0; x < cells[0]; ++x)
        for (const auto& [p0, q0] : unit) {
          const Node p{p0[0] + 2 * int(x), p0[1] + 2 * int(y), p0[2] + 2 * int(z)};
          const Node q{q0[0] + 2 * int(x), q0[1] + 2 * int(y), q0[2] + 2 * int(z)};
          auto k = std::make_pair(key(p), key(q));
          if (k.first > k.second) std::swap(k.first, k.second);
          if (seen.insert(k).second) out.push_back({world(p), world(q)});
        }
  return out;
}

json expandObjectArray(const JsonAt& n, const ObjectArrayContext& ctx, std::vector<Object>& out) {
  const std::string type = n.at("type").string();
  const std::string name = n.has("name") ? n.at("name").string() : std::string();
  const json material = n.has("material") ? ctx.parseMaterial(n.at("material")) : json();
  const auto filePath = [&](const JsonAt& f) {
    std::filesystem::path p = f.string();
    if (p.is_relative()) p = ctx.baseDir / p;
    return p;
  };
  const auto located = [&](const JsonAt& at, auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      at.fail(e.what());
    }
  };

  if (type == "spheres") {
    n.requireObject(
        {"type", "name", "material", "centers", "radii", "radius", "file", "radius_scale"});
    const double scale = n.has("radius_scale") ? n.at("radius_scale").positive() : 1.0;
    const double fixed = n.has("radius") ? n.at("radius").positive() : 0.0;
    SphereList s;
    if (n.has("file")) {
      if (n.has("centers") || n.has("radii")) n.fail("give either file or centers/radii, not both");
      const JsonAt f = n.at("file");
      located(f, [&] { s = readSphereFile(filePath(f), fixed); });
    } else {
      s.centers = pointArray(n.at("centers"));
      s.radii = inlineRadii(n, s.centers.size(), "centers", fixed, "center");
    }
    out.reserve(out.size() + s.centers.size());
    for (std::size_t i = 0; i < s.centers.size(); ++i)
      out.push_back(
          makeObject("sphere", std::make_shared<Sphere>(s.centers[i], scale * s.radii[i]), name));
    return material;
  }
  if (type == "capsules") {
    n.requireObject({"type", "name", "material", "a", "b", "radii", "radius", "file"});
    const double fixed = n.has("radius") ? n.at("radius").positive() : 0.0;
    CapsuleList c;
    if (n.has("file")) {
      if (n.has("a") || n.has("b") || n.has("radii"))
        n.fail("give either file or a/b/radii, not both");
      const JsonAt f = n.at("file");
      located(f, [&] { c = readCapsuleFile(filePath(f), fixed); });
    } else {
      c.a = pointArray(n.at("a"));
      c.b = pointArray(n.at("b"));
      if (c.b.size() != c.a.size())
        n.at("b").fail(fmt::format("has {} entries but a has {}", c.b.size(), c.a.size()));
      c.radii = inlineRadii(n, c.a.size(), "a", fixed, "capsule");
    }
    out.reserve(out.size() + c.a.size());
    for (std::size_t i = 0; i < c.a.size(); ++i)
      out.push_back(
          makeObject("segment", std::make_shared<Capsule>(c.a[i], c.b[i], c.radii[i]), name));
    return material;
  }
  // The lattice.
  n.requireObject(
      {"type", "name", "material", "cell", "cell_size", "radius", "origin", "cells", "clip"});
  const JsonAt cellNode = n.at("cell");
  const std::string cell = cellNode.string();
  Vec3 size;
  const JsonAt cs = n.at("cell_size");
  if (cs.raw().is_array()) {
    size = cs.vec3();
    for (int a = 0; a < 3; ++a)
      if (!(size[a] > 0)) cs.at(a).fail(fmt::format("must be positive (got {:g})", size[a]));
  } else {
    size = Vec3(cs.positive());
  }
  const double radius = n.at("radius").positive();
  std::array<std::int64_t, 3> cells{};
  Vec3 origin(0.0);
  Object clip;
  const bool clipped = n.has("clip");
  if (clipped) {
    if (n.has("cells")) n.fail("give either cells or clip, not both");
    clip = ctx.parseObject(n.at("clip"));
    const Aabb b = clip.shape->bounds();
    origin = n.has("origin") ? n.at("origin").vec3() : b.lo;
    for (int a = 0; a < 3; ++a) {
      const double c = std::ceil((b.hi[a] - origin[a]) / size[a]);
      if (!(c >= 1.0 && c <= 1e5))
        n.at("clip").fail(
            fmt::format("its bounds need {:g} cells along axis {} (1 to 100000)", c, a));
      cells[a] = static_cast<std::int64_t>(c);
    }
  } else {
    const JsonAt cn = n.at("cells");
    if (cn.arraySize() != 3) cn.fail("must be an array of 3 positive integers");
    for (int a = 0; a < 3; ++a) cells[a] = cn.at(a).integer(1, 100000);
    if (n.has("origin")) origin = n.at("origin").vec3();
  }
  if (double(cells[0]) * double(cells[1]) * double(cells[2]) > 1e8)
    n.fail(
        fmt::format("{} x {} x {} cells is over the limit of 1e8", cells[0], cells[1], cells[2]));
  const std::size_t before = out.size();
  std::vector<std::pair<Vec3, Vec3>> struts;
  located(cellNode, [&] { struts = latticeStruts(cell, origin, size, cells); });
  for (const auto& [a, b] : struts) {
    // Clipped: struts with both ends inside the clip solid (whole struts, so
    // every node of the result is a real joint).
    if (clipped && !(clip.shape->signedDistance(a) <= 0.0 && clip.shape->signedDistance(b) <= 0.0))
      continue;
    out.push_back(makeObject("segment", std::make_shared<Capsule>(a, b, radius), name));
  }
  if (clipped && out.size() == before) n.at("clip").fail("no strut lies inside the clip object");
  return material;
}

}  // namespace vs
