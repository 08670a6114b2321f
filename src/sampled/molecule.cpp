#include "volsample/sampled/molecule.h"

#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "volsample/core/error.h"
#include "volsample/voxelize/provenance.h"

namespace vs {

std::vector<Atom> readXyz(const std::string& path) {
  return readXyzAtoms(path, [&](const Atom& a) {
    if (!findElement(a.element))
      throw Error(fmt::format("{}:{}: unknown element '{}'", path, a.line, a.element));
  });
}

Volume moleculeDensity(const std::vector<Atom>& atoms, const MoleculeOptions& o) {
  if (atoms.empty()) throw Error("molecule: no atoms");
  if (!(o.spacing > 0) || !(o.margin >= 0) || !(o.sigmaScale > 0))
    throw Error("molecule: spacing and sigma scale must be positive, margin not negative");
  struct Gauss {
    Vec3 c;
    double amp, inv2s2, cut2;
  };
  std::vector<Gauss> g;
  Aabb box;
  for (const Atom& a : atoms) {
    const Element* e = findElement(a.element);
    if (!e) throw Error(fmt::format("molecule: unknown element '{}'", a.element));
    const double s = o.sigmaScale * e->vanDerWaalsRadius;
    g.push_back({a.position, e->atomicNumber * std::pow(2.0 * kPi * s * s, -1.5),
                 1.0 / (2.0 * s * s), 16.0 * s * s});
    box.expand(a.position);
  }
  Grid grid;
  grid.spacing = Vec3(o.spacing);
  grid.origin = box.lo - Vec3(o.margin);
  for (int a = 0; a < 3; ++a) {
    const double n = std::ceil((box.hi[a] - box.lo[a] + 2.0 * o.margin) / o.spacing) + 1.0;
    if (n > 4096)
      throw Error(fmt::format("molecule: {} voxels along axis {}; raise the spacing", n, a));
    grid.dims[a] = static_cast<std::int64_t>(n);
  }
  Volume vol(grid, DType::Float32);
  float* out = vol.as<float>();
  const int threads = o.threads > 0
                          ? o.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  // One task per z slice; each voxel adds its atoms in file order.
  tbb::parallel_for(std::int64_t(0), grid.dims[2], [&](std::int64_t k) {
    const double z = grid.worldFromIndex(0, 0, k).z;
    std::vector<const Gauss*> near;
    for (const Gauss& a : g)
      if ((z - a.c.z) * (z - a.c.z) <= a.cut2) near.push_back(&a);
    for (std::int64_t j = 0; j < grid.dims[1]; ++j) {
      float* line = out + grid.linear(0, j, k);
      for (std::int64_t i = 0; i < grid.dims[0]; ++i) {
        const Vec3 p = grid.worldFromIndex(i, j, k);
        double rho = 0.0;
        for (const Gauss* a : near) {
          const double r2 = glm::dot(p - a->c, p - a->c);
          if (r2 <= a->cut2) rho += a->amp * std::exp(-r2 * a->inv2s2);
        }
        line[i] = static_cast<float>(rho);
      }
    }
  });
  auto& md = vol.metadata();
  md[std::string(kMoleculeAtomsKey)] = fmt::format("{}", atoms.size());
  md[std::string(kMoleculeSigmaScaleKey)] = fmt::format("{:g}", o.sigmaScale);
  md[std::string(kMoleculeUnitsKey)] = "electrons per cubic angstrom; world units angstrom";
  return vol;
}

}  // namespace vs
