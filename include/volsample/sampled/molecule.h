// A simulated dataset for Figure 7 ("simulated molecule reflected onto volume
// sampled mirrors"): an electron-density-like field summed from Gaussian atom
// densities at atom positions, on a grid fitted around the molecule.
//
//   rho(x) = sum_a Z_a (2 pi s_a^2)^(-3/2) exp(-|x - x_a|^2 / (2 s_a^2)),
//   s_a = sigmaScale * (van der Waals radius of a's element),
//
// so each atom carries its Z electrons. Every voxel sums its atoms in file
// order (cut off at 4 s_a, where a Gaussian is below 3.4e-4 of its peak), so
// the result is the same for any thread count.
#pragma once

#include <string>
#include <vector>

#include "volsample/core/math.h"
#include "volsample/core/volume.h"
#include "volsample/sampled/atoms.h"

namespace vs {

/// Reads an XYZ file (sampled/atoms.h, readXyzAtoms) whose elements all are
/// in the element table. Throws vs::Error naming the file and line for
/// anything malformed, an unknown element or a count that disagrees.
std::vector<Atom> readXyz(const std::string& path);

struct MoleculeOptions {
  double spacing = 0.2;           // grid spacing, angstroms
  double margin = 3.0;            // grid margin around the atoms, angstroms
  double sigmaScale = 1.0 / 3.0;  // Gaussian width per van der Waals radius
  int threads = 0;                // 0 = all cores
};

/// The density on a float32 grid (electrons per cubic angstrom) whose world
/// units are angstroms. Throws vs::Error for no atoms, bad options or a grid
/// too large for memory.
Volume moleculeDensity(const std::vector<Atom>& atoms, const MoleculeOptions& options = {});

}  // namespace vs
