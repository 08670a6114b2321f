// volsample tables [--filter K] [--radius R] [--sigma S]: the Eq. 1 lookup
// tables built for a filter, with their sizes and numerical errors.
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <string>

#include "choices.h"
#include "commands.h"
#include "volsample/core/math.h"
#include "volsample/filters/eq1_tables.h"

namespace vs_cli {

namespace {

int runTables(const std::string& kernel, double radius, double sigma) {
  const vs::Filter filter({vs::parseKernel(kernel), radius, sigma});
  if (!filter.info().radial) {
    // The voxel's own cell is not a radial weight: no Eq. 1 table exists for it.
    std::printf("filter %s: the voxel's own cell (partial volumes), no Eq. 1 tables\n",
                kernel.c_str());
    return 0;
  }
  const vs::Eq1Tables t(filter);
  std::printf("filter %s, radius %g voxels%s\n", kernel.c_str(), radius,
              filter.info().takesSigma ? fmt::format(", sigma {:g}", filter.sigma()).c_str() : "");
  std::printf("%-44s %8s %12s %12s %12s\n", "table", "samples", "quadrature", "interp",
              "max error");
  auto row = [](const vs::DensityTable& d) {
    std::printf("%-44s %8d %12.2e %12.2e %12.2e\n", d.name().c_str(), d.size(), d.quadratureError(),
                d.interpolationError(), d.maxError());
  };
  row(t.halfSpace());
  row(t.planeMarginal());
  row(t.radialMass());
  for (double a : {1.0, 2.0, 4.0, 8.0, 16.0, 64.0}) row(*t.sphere(a));
  for (double a : {1.0, 2.0, 4.0, 16.0}) row(*t.tube(a));
  for (double th : {0.5, 1.0, 2.0}) row(*t.slab(th));
  const vs::DensityTable2D& q = t.quadrant();
  std::printf("%-44s %5dx%-4d %12.2e %12.2e %12.2e\n", q.name().c_str(), q.size(), q.size(),
              q.quadratureError(), q.interpolationError(), q.maxError());
  using vs::EntityKind;
  for (const vs::EntityClass& c :
       {vs::EntityClass{EntityKind::SolidEdge, vs::kPi / 2},
        vs::EntityClass{EntityKind::SolidVertex, 0.0},
        vs::EntityClass{EntityKind::SolidVertex, 0.35}, vs::EntityClass{EntityKind::PlateEdge, 1.0},
        vs::EntityClass{EntityKind::PlateVertex, 1.0, vs::kPi / 2},
        vs::EntityClass{EntityKind::PlateVertex, 1.0, 1.5 * vs::kPi}})
    row(*t.entity(c));
  return 0;
}

}  // namespace

Subcommand addTablesCommand(CLI::App& app) {
  struct Args {
    std::string kernel{vs::kernelName(vs::FilterSpec{}.kernel)};
    double radius = 3.0, sigma = 0.0;
  };
  auto a = std::make_shared<Args>();
  auto* tables = app.add_subcommand(
      "tables", "Print the Eq. 1 lookup tables' sizes and numerical errors for a filter");
  tables->add_option("--filter", a->kernel, kernelList() + ". Default: bartlett")
      ->check(CLI::IsMember(kernelNames()));
  tables->add_option("--radius", a->radius, "Filter radius in voxels. Default: 3");
  tables->add_option("--sigma", a->sigma, "Gaussian sigma in voxels. Default: radius / 2");
  return {tables, [a] { return runTables(a->kernel, a->radius, a->sigma); }};
}

}  // namespace vs_cli
