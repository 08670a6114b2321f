#include "volsample/sampled/molecule.h"

#include <fmt/format.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "volsample/core/error.h"

namespace vs {

namespace {

struct Element {
  const char* symbol;
  int z;
  double vdw;  // van der Waals radius, angstroms (Bondi 1964)
};
constexpr Element kElements[] = {{"H", 1, 1.20},  {"C", 6, 1.70},   {"N", 7, 1.55},
                                 {"O", 8, 1.52},  {"F", 9, 1.47},   {"P", 15, 1.80},
                                 {"S", 16, 1.80}, {"CL", 17, 1.75}, {"FE", 26, 1.94}};

const Element* findElement(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const Element& e : kElements)
    if (s == e.symbol) return &e;
  return nullptr;
}

}  // namespace

std::vector<Atom> readXyz(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("{}: cannot open", path));
  std::string line;
  long long count = -1;
  if (!std::getline(in, line) || !(std::istringstream(line) >> count) || count <= 0)
    throw Error(fmt::format("{}:1: expected a positive atom count", path));
  std::getline(in, line);  // comment
  std::vector<Atom> atoms;
  for (int no = 3; std::getline(in, line); ++no) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ls(line);
    Atom a;
    if (!(ls >> a.element >> a.position.x >> a.position.y >> a.position.z))
      throw Error(fmt::format("{}:{}: expected 'element x y z'", path, no));
    if (!findElement(a.element))
      throw Error(fmt::format("{}:{}: unknown element '{}'", path, no, a.element));
    if (!allFinite(a.position)) throw Error(fmt::format("{}:{}: non-finite position", path, no));
    atoms.push_back(a);
  }
  if (static_cast<long long>(atoms.size()) != count)
    throw Error(fmt::format("{}: the header says {} atoms but the file lists {}", path, count,
                            atoms.size()));
  return atoms;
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
    const double s = o.sigmaScale * e->vdw;
    g.push_back(
        {a.position, e->z * std::pow(2.0 * kPi * s * s, -1.5), 1.0 / (2.0 * s * s), 16.0 * s * s});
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
  md["volsample_molecule_atoms"] = fmt::format("{}", atoms.size());
  md["volsample_molecule_sigma_scale"] = fmt::format("{:g}", o.sigmaScale);
  md["volsample_molecule_units"] = "electrons per cubic angstrom; world units angstrom";
  return vol;
}

}  // namespace vs
