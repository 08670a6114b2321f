// The boundary between libvolsample and libvolsample_vdb.so, the module that
// holds everything that needs OpenVDB (src/io/vdb_module/). Internal to src/io/.
//
// OpenVDB and its dependencies (Boost, Imath, ...) cost a process tens of
// milliseconds of dynamic loading, so only the first .vdb read or written
// loads them: vdb.cpp dlopens the module, resolves VOLSAMPLE_VDB_ENTRY and
// calls through this table. Module and library come from the same build (the
// table's first fields check that); the module carries its own copy of the
// library objects it uses (linked from libvolsample.a with their symbols
// hidden), so the one piece of process state those read, the memory ceiling
// of checkAllocation, is copied into the module before each call.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "volsample/core/volume.h"
#include "volsample/io/vdb.h"
#include "volsample/voxelize/voxel_sink.h"

#define VOLSAMPLE_VDB_ENTRY volsample_vdb_module_v1
#define VOLSAMPLE_VDB_ENTRY_NAME "volsample_vdb_module_v1"

namespace vs::vdb_module {

constexpr std::uint32_t kAbiVersion = 1;  // bump with any change to Api

struct Api {
  std::uint32_t abiVersion;    // kAbiVersion
  std::uint32_t sizeofVolume;  // sizeof(Volume) and sizeof(Grid) of the module's build
  std::uint32_t sizeofGrid;
  Volume (*read)(const std::string& path);  // readVdb
  Grid (*grid)(const std::string& path);    // readVdbGrid
  void (*write)(const Volume& volume, const std::string& path, VdbCompression compression);
  std::unique_ptr<VoxelSink> (*sink)(const std::string& path, VdbCompression compression);
  void (*setMemoryLimit)(std::uint64_t bytes);  // the module's copy of vs::setMemoryLimit
};

}  // namespace vs::vdb_module

/// The module's one exported symbol.
extern "C" const vs::vdb_module::Api* VOLSAMPLE_VDB_ENTRY();
