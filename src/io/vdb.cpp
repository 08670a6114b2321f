// io/vdb.h on the library's side: finds and opens libvolsample_vdb.so once
// (vdb_module_api.h) and forwards every call to it. Nothing here includes
// OpenVDB, so neither the CLI nor the Python module links it.
#include "volsample/io/vdb.h"

#include <dlfcn.h>
#include <fmt/format.h>
#include <link.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

#include "vdb_module_api.h"
#include "volsample/core/error.h"

#ifndef VOLSAMPLE_VDB_MODULE_FILE
#define VOLSAMPLE_VDB_MODULE_FILE "libvolsample_vdb.so"
#endif
#ifndef VOLSAMPLE_BINDIR_TO_LIBDIR  // bin/ -> lib/ of an install (CMakeLists.txt)
#define VOLSAMPLE_BINDIR_TO_LIBDIR "../lib"
#endif

namespace vs {

namespace {

namespace fs = std::filesystem;
using vdb_module::Api;

// The folder of the object that holds this code: the executable when
// libvolsample is linked in statically (dladdr names it only by argv[0], so
// /proc/self/exe), else the shared object (the Python module).
fs::path libraryFolder() {
  Dl_info info{};
  link_map* map = nullptr;
  if (::dladdr1(reinterpret_cast<void*>(&libraryFolder), &info, reinterpret_cast<void**>(&map),
                RTLD_DL_LINKMAP) != 0 &&
      map != nullptr && map->l_name != nullptr && map->l_name[0] != '\0') {
    std::error_code ec;
    const fs::path p = fs::canonical(map->l_name, ec);
    return ec ? fs::path(map->l_name).parent_path() : p.parent_path();
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

const Api& loadModule() {
  static const Api* api = nullptr;
  static std::string failure;
  static std::once_flag once;
  std::call_once(once, [] {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("VOLSAMPLE_VDB_MODULE"); env && *env) {
      candidates.push_back(env);
    } else {
      const fs::path dir = libraryFolder();
      if (!dir.empty()) {
        candidates.push_back((dir / VOLSAMPLE_VDB_MODULE_FILE).string());
        candidates.push_back(
            (dir / VOLSAMPLE_BINDIR_TO_LIBDIR / VOLSAMPLE_VDB_MODULE_FILE).lexically_normal());
      }
      candidates.push_back(VOLSAMPLE_VDB_MODULE_FILE);  // the loader's search (RUNPATH, ...)
    }
    // The first place's problem is the message (a file that is there but does
    // not load, OpenVDB itself missing say, ends the search), then where else we looked.
    std::string why, also;
    for (const std::string& path : candidates) {
      const bool bare = path.find('/') == std::string::npos;
      std::string problem;
      bool stop = false;
      if (!bare && ::access(path.c_str(), F_OK) != 0) {
        problem = fmt::format("{}: no such file", path);
      } else if (void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL)) {  // never closed
        auto entry = reinterpret_cast<const Api* (*)()>(::dlsym(handle, VOLSAMPLE_VDB_ENTRY_NAME));
        const Api* a = entry ? entry() : nullptr;
        if (a && a->abiVersion == vdb_module::kAbiVersion && a->sizeofVolume == sizeof(Volume) &&
            a->sizeofGrid == sizeof(Grid)) {
          api = a;
          return;
        }
        problem = fmt::format("{}: not the OpenVDB module of this volsample build", path);
        stop = true;
      } else {
        const char* e = ::dlerror();
        problem = e ? e : path;
        stop = !bare;
      }
      if (why.empty())
        why = problem;
      else
        also += fmt::format("{}{}", also.empty() ? "; also looked for " : ", ", path);
      if (stop) break;
    }
    failure = fmt::format("OpenVDB support not found: {}{} (VOLSAMPLE_VDB_MODULE=PATH names {})",
                          why, also, VOLSAMPLE_VDB_MODULE_FILE);
  });
  if (!api) throw Error(failure);
  // The module's copy of the memory ceiling follows the library's.
  api->setMemoryLimit(memoryLimit());
  return *api;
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
