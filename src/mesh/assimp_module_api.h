// The boundary between libvolsample and libvolsample_assimp.so, the module
// that reads the mesh formats other than OFF through assimp
// (src/mesh/assimp_module/). Internal to src/mesh/.
//
// libassimp (and draco behind it) has about 45,000 relocations that the
// dynamic loader applies at start-up, 7-8 ms of every process that links it,
// whatever it does; so only the first OBJ, STL, PLY, glTF, ... read loads it:
// mesh_io.cpp opens the module (core/plugin_module.h) and calls through this
// table. The module links nothing of libvolsample: it fills plain vectors and
// reports a problem as a message, so no exception crosses the boundary.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "volsample/core/math.h"

#define VOLSAMPLE_ASSIMP_ENTRY volsample_assimp_module_v1
#define VOLSAMPLE_ASSIMP_ENTRY_NAME "volsample_assimp_module_v1"

namespace vs::assimp_module {

constexpr std::uint32_t kAbiVersion = 1;  // bump with any change to Api

using Tri = std::array<std::uint32_t, 3>;

struct Api {
  std::uint32_t abiVersion;  // kAbiVersion
  std::uint32_t sizeofVec3;  // sizeof(Vec3) of the module's build
  /// Reads the mesh file `path`: appends its vertices, in the file's world
  /// space (node transforms applied), and its faces fan-triangulated (points
  /// and lines skipped). Returns "" or the error message, which names the file.
  std::string (*read)(const std::string& path, std::vector<Vec3>& verts, std::vector<Tri>& tris);
};

}  // namespace vs::assimp_module

/// The module's one exported symbol.
extern "C" const vs::assimp_module::Api* VOLSAMPLE_ASSIMP_ENTRY();
