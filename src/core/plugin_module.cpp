#include "volsample/core/plugin_module.h"

#include <dlfcn.h>
#include <fmt/format.h>
#include <link.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "volsample/core/error.h"

#ifndef VOLSAMPLE_BINDIR_TO_LIBDIR  // bin/ -> lib/ of an install (CMakeLists.txt)
#define VOLSAMPLE_BINDIR_TO_LIBDIR "../lib"
#endif

namespace vs {

namespace {

namespace fs = std::filesystem;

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

}  // namespace

const void* openPluginModule(const PluginModule& module,
                             const std::function<const void*(void* entry)>& open) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv(module.envVar); env && *env) {
    candidates.push_back(env);
  } else {
    const fs::path dir = libraryFolder();
    if (!dir.empty()) {
      candidates.push_back((dir / module.file).string());
      candidates.push_back((dir / VOLSAMPLE_BINDIR_TO_LIBDIR / module.file).lexically_normal());
    }
    candidates.push_back(module.file);  // the loader's search (RUNPATH, ...)
  }
  // The first place's problem is the message (a file that is there but does
  // not load ends the search), then where else we looked.
  std::string why, also;
  for (const std::string& path : candidates) {
    const bool bare = path.find('/') == std::string::npos;
    std::string problem;
    bool stop = false;
    if (!bare && ::access(path.c_str(), F_OK) != 0) {
      problem = fmt::format("{}: no such file", path);
    } else if (void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL)) {  // never closed
      void* entry = ::dlsym(handle, module.entry);
      if (const void* table = entry ? open(entry) : nullptr) return table;
      problem = fmt::format("{}: not {} of this volsample build", path, module.purpose);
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
  throw Error(fmt::format("{} not found: {}{} ({}=PATH names {})", module.what, why, also,
                          module.envVar, module.file));
}

}  // namespace vs
