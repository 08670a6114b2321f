// Atoms: the one element table and the one XYZ reader, shared by the molecule
// field of Figure 7 (sampled/molecule.h: Z and the van der Waals radius set
// each atom's Gaussian) and the "spheres" objects of a scene (scene/
// object_arrays.h: the van der Waals radius is the sphere's radius).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "volsample/core/math.h"

namespace vs {

struct Element {
  std::string_view symbol;   // upper case: "H", "CL"
  int atomicNumber;          // Z, the electrons of a neutral atom
  double vanDerWaalsRadius;  // angstroms
};

/// The element of a symbol (case-insensitive), or null when the table has none.
const Element* findElement(std::string_view symbol);

struct Atom {
  std::string element;   // "C", "H", ... (case-insensitive on input)
  Vec3 position;         // angstroms
  std::size_t line = 0;  // its line in the XYZ file (1-based), for error messages
};

/// The atoms of an XYZ file: an atom count, a comment line, then "El x y z"
/// lines (more columns are ignored, blank lines skipped). Throws vs::Error
/// naming the file and line for anything malformed or a count that disagrees
/// with the lines. Elements are not checked here: `check`, when given, sees
/// each atom as it is read and throws for what its caller cannot use.
std::vector<Atom> readXyzAtoms(const std::string& path,
                               const std::function<void(const Atom&)>& check = {});

}  // namespace vs
