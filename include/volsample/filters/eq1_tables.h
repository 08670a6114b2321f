// Density lookup tables computed from Eq. 1, one per kind of entity (Fig. 3),
// cached per filter so no table is ever computed twice, and built lazily: a
// table is computed the first time it is asked for (thread-safe, once), so a
// command pays only for the tables its scene and model read (the point model
// reads none). The values do not depend on the order tables are asked for.
//
// All arguments are in voxel units (the filter radius R is in voxel units too).
// Profile arguments are signed distances to the entity's surface, negative
// inside, unless stated otherwise:
//   halfSpace(s)        a solid's face: D(s), D(0) = 1/2, D(-s) = 1 - D(s)
//   planeMarginal(z)    the thin-plane profile: density per unit thickness of an
//                       infinitely thin plate at distance z (the filter's 1D marginal)
//   radialMass(r)       fraction of the filter's mass within distance r of its centre
//   slab(t)(s)          a plate of thickness t, s = |z| - t/2
//   sphere(a)(s)        a ball of radius a, s = |p - c| - a        (Fig. 2)
//   tube(a)(s)          an infinite cylinder of radius a, s = rho - a
//   entity(class)(d)    the paper model's table of a shape's entity class
//                       (edges, vertices: d = distance to the edge line or vertex,
//                       evaluated along the entity's outward bisector)
// Each table states its numerical error (DensityTable::maxError).
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "volsample/filters/density_table.h"
#include "volsample/filters/filter.h"
#include "volsample/shapes/shape.h"

namespace vs {

class Eq1Integrator;

class Eq1Tables {
 public:
  using TablePtr = std::shared_ptr<const DensityTable>;

  /// Shared instance per filter (tables are immutable once built).
  static std::shared_ptr<Eq1Tables> forFilter(const Filter& filter);
  /// Builds no table: each is built on its first use.
  explicit Eq1Tables(const Filter& filter);
  ~Eq1Tables();

  const Filter& filter() const { return filter_; }

  const DensityTable& halfSpace() const;
  const DensityTable& planeMarginal() const;
  const DensityTable& radialMass() const;
  /// The filter integrated along a line, tabulated against the chord's half-length.
  const DensityTable& lineMarginal() const;

  /// The names of the tables built so far (the four above, the quadrant, the
  /// integrators and the cached ones), for tests and diagnostics.
  std::vector<std::string> builtTables() const;

  TablePtr slab(double thickness) const;
  TablePtr sphere(double radius) const;
  TablePtr tube(double radius) const;
  /// Two perpendicular half-spaces (a box edge), by the signed distances a, b to
  /// their planes: the 2D integral of the filter's line marginal over a quadrant.
  const DensityTable2D& quadrant() const;
  double quadrantDirect(double a, double b, double* error = nullptr) const;

  /// Three mutually perpendicular half-spaces (a box corner), by the signed
  /// distances to their planes: a nested integral over cross-sections (no table).
  double octantDirect(double a, double b, double c) const;

  /// Unnormalized Eq. 1 table of a paper-model entity class (lengths in voxel units).
  TablePtr entity(const EntityClass& cls) const;

  /// Direct (non-tabulated) evaluations, used to build the tables and by tests.
  double halfSpaceDirect(double s, double* error = nullptr) const;
  double sphereDirect(double radius, double s, double* error = nullptr) const;
  double tubeDirect(double radius, double s, double* error = nullptr) const;
  double planeMarginalDirect(double z, double* error = nullptr) const;

  /// The numerical Eq. 1 integrator used for entity tables and the exact model.
  const Eq1Integrator& integrator() const;
  /// A finer integrator for building tables.
  const Eq1Integrator& tableIntegrator() const;

 private:
  // One lazily built base table.
  struct LazyTable {
    std::once_flag once;
    std::unique_ptr<const DensityTable> table;
    std::atomic<const DensityTable*> ready{nullptr};  // table, once built
  };
  const DensityTable& lazy(LazyTable& slot, const std::function<DensityTable()>& build) const;
  TablePtr cached(const std::string& key, const std::function<DensityTable()>& build) const;
  double lineMarginalDirect(double u, double* error) const;

  Filter filter_;
  mutable LazyTable halfSpace_, planeMarginal_, radialMass_, lineMarginal_;
  mutable std::once_flag integratorsOnce_;
  mutable std::unique_ptr<Eq1Integrator> integrator_, tableIntegrator_;
  mutable std::once_flag quadrantOnce_;
  mutable std::unique_ptr<DensityTable2D> quadrant_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, TablePtr> cache_;
  mutable std::vector<std::string> built_;  // builtTables(), but the cached ones
};

}  // namespace vs
