// What the voxelizer test files share: objects of one primitive or a CSG node,
// grids, cached filter tables, one voxelize() call and stored values.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "test_support.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/shapes/all.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs::voxelizer_test {

inline constexpr Model kModels[] = {Model::Paper, Model::Distance, Model::Exact, Model::Point};

inline std::string name(Model m) { return std::string(modelName(m)); }

using test::leaf;

inline Object sphereObj(const Vec3& c, double r) {
  return leaf("sphere", std::make_shared<Sphere>(c, r));
}

inline Object boxObj(const Vec3& lo, const Vec3& hi) {
  return leaf("box", std::make_shared<Box>(Box::fromMinMax(lo, hi)));
}

inline Object csgObj(CsgOp op, std::vector<Object> children) {
  Object o;
  o.type = "csg";
  std::vector<ShapePtr> shapes;
  for (const Object& c : children) shapes.push_back(c.shape);
  o.shape = std::make_shared<CsgShape>(op, shapes);
  o.node = CsgNode{op, false, std::move(children)};
  return o;
}

inline Grid cubeGrid(std::int64_t n) {
  Grid g;
  g.dims = {n, n, n};
  return g;
}

// Eq1Tables::forFilter caches weak pointers: keep the tables of every filter
// used here alive so that each voxelize() call does not rebuild them.
inline std::shared_ptr<Eq1Tables> tablesFor(const FilterSpec& spec) {
  static std::map<std::string, std::shared_ptr<Eq1Tables>> keep;
  const Filter filter(spec);
  auto& t = keep[filter.key()];
  if (!t) t = Eq1Tables::forFilter(filter);
  return t;
}

inline VoxelizeResult vox(const Grid& g, const std::vector<Object>& objects, Model model,
                          DType dtype = DType::Float32, int threads = 0, FilterSpec filter = {}) {
  tablesFor(filter);
  VoxelizeOptions opt;
  opt.model = model;
  opt.dtype = dtype;
  opt.threads = threads;
  opt.filter = filter;
  return voxelize(g, objects, opt);
}

inline std::size_t count(const Volume& v) {
  return static_cast<std::size_t>(v.grid().voxelCount());
}

// Stored value of voxel `idx` as a double in stored units (0..255, 0..65535, D).
inline double stored(const Volume& v, std::size_t idx) {
  switch (v.dtype()) {
    case DType::UInt8:
      return v.as<std::uint8_t>()[idx];
    case DType::UInt16:
      return v.as<std::uint16_t>()[idx];
    case DType::Float32:
      return v.as<float>()[idx];
  }
  return -1;
}

inline double fullValue(DType t) {
  return t == DType::UInt8 ? 255.0 : (t == DType::UInt16 ? 65535.0 : 1.0);
}

}  // namespace vs::voxelizer_test
