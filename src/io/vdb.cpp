// io/vdb.h on the library's side: finds and opens libvolsample_vdb.so once
// (vdb_module_api.h) and forwards every call to it. Nothing here includes
// OpenVDB, so neither the CLI nor the Python module links it.
#include "volsample/io/vdb.h"

#include "vdb_module_api.h"
#include "volsample/core/error.h"
#include "volsample/core/plugin_module.h"

#ifndef VOLSAMPLE_VDB_MODULE_FILE
#define VOLSAMPLE_VDB_MODULE_FILE "libvolsample_vdb.so"
#endif

namespace vs {

namespace {

using vdb_module::Api;

const Api& loadModule() {
  static const LazyPluginModule<Api> module(
      {"OpenVDB support", VOLSAMPLE_VDB_MODULE_FILE, "VOLSAMPLE_VDB_MODULE",
       VOLSAMPLE_VDB_ENTRY_NAME, "the OpenVDB module"},
      [](const Api& a) {
        return a.abiVersion == vdb_module::kAbiVersion && a.sizeofVolume == sizeof(Volume) &&
               a.sizeofGrid == sizeof(Grid);
      });
  const Api& api = module.get();
  // The module's copy of the memory ceiling follows the library's.
  api.setMemoryLimit(memoryLimit());
  return api;
}

}  // namespace

void writeVdb(const Volume& volume, const std::string& path, VdbCompression compression) {
  loadModule().write(volume, path, compression);
}

Volume readVdb(const std::string& path) { return loadModule().read(path); }

Grid readVdbGrid(const std::string& path) { return loadModule().grid(path); }

VdbFileSink::VdbFileSink(std::string path, VdbCompression compression)
    : impl_(loadModule().sink(path, compression)) {}
VdbFileSink::~VdbFileSink() = default;

void VdbFileSink::begin(const Grid& grid, const IndexBox& region, DType dtype,
                        const std::map<std::string, std::string>& metadata) {
  loadModule();  // the ceiling, as above
  impl_->begin(grid, region, dtype, metadata);
}

SlabView VdbFileSink::acquire(const IndexBox& box) { return impl_->acquire(box); }

void VdbFileSink::commit(const SlabView& slab) { impl_->commit(slab); }

void VdbFileSink::finish() { impl_->finish(); }

}  // namespace vs
