#include "volsample/voxelize/object_reach.h"

#include <fmt/format.h>

#include <memory>

#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/filters/filter.h"
#include "volsample/models/density_model.h"

namespace vs {

std::vector<IndexBox> objectReaches(const Grid& grid, const std::vector<Object>& objects,
                                    const VoxelizeOptions& options) {
  const IndexBox region = options.region ? *options.region : grid.box();
  checkRegion(grid, region, options.region ? "region" : "the grid");
  const Filter filter(options.filter);
  const auto tables = Eq1Tables::forFilter(filter);
  const double u = grid.voxelUnit();

  std::vector<IndexBox> reaches;
  reaches.reserve(objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const Object& obj = objects[o];
    try {
      // The writer voxelizeToSink makes for this object (voxelizer.cpp, step 1):
      // the shape's own writer (a mesh's narrow band) or the generic one, whose
      // reach is the object's bounds dilated by the filter support (a CSG node
      // always takes the generic one: makeObjectWriter).
      // The cell filter (not under point) takes the cell writer for every object.
      const bool cell = options.filter.kernel == Kernel::Cell && options.model != Model::Point;
      if (cell) {
        WriterContext context{&grid, region, options.model, nullptr, tables.get()};
        context.cell = true;
        context.object = &obj;
        reaches.push_back(makeObjectWriter(context)->reach());
        continue;
      }
      const ObjectDensity density(obj, options.model, tables, u);
      const WriterContext context{&grid, region, options.model, &density, tables.get()};
      reaches.push_back(makeObjectWriter(context)->reach());
    } catch (const Error& e) {
      throw Error(fmt::format("objects[{}] ({}): {}", o, obj.type, e.what()));
    }
  }
  return reaches;
}

}  // namespace vs
