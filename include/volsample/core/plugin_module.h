// Optional parts of the library that live in modules opened on first use
// (dlopen), so that a process pays their libraries' dynamic loading only when
// it needs them: libvolsample_vdb.so (OpenVDB, io/vdb.h) and
// libvolsample_assimp.so (mesh formats other than OFF, mesh/mesh.h).
#pragma once

#include <functional>
#include <mutex>
#include <string>

#include "volsample/core/error.h"

namespace vs {

/// What to open and how to recognise it.
struct PluginModule {
  const char* what;     // for messages: "OpenVDB support"
  const char* file;     // "libvolsample_vdb.so"
  const char* envVar;   // a variable naming the file instead of the search: "VOLSAMPLE_VDB_MODULE"
  const char* entry;    // the module's one exported function, returning its table
  const char* purpose;  // for messages: "the OpenVDB module"
};

/// Opens `module` and returns what `open` makes of its entry point: the
/// caller calls it as the function it is (a table's getter) and returns the
/// table, or null where it is not this build's (ABI and size fields).
/// Looks in the folder of the object that holds libvolsample (the program, or
/// the Python module), in that folder's install library folder (bin/ ->
/// lib/), then the dynamic loader's own search; the environment variable, when
/// set, names the one file to open. The first place with a file that does not
/// load (its own libraries missing, say) ends the search. Throws Error naming
/// the problem and the places looked in. Not cached: callers keep the result
/// (modules are never closed).
const void* openPluginModule(const PluginModule& module,
                             const std::function<const void*(void* entry)>& open);

/// A module whose entry point returns a `const Api*`, opened on the first
/// get() of the process: the table, where `ours` accepts it, or the Error of
/// the first attempt, thrown again by every get().
template <class Api>
class LazyPluginModule {
 public:
  LazyPluginModule(PluginModule module, bool (*ours)(const Api&)) : module_(module), ours_(ours) {}

  const Api& get() const {
    std::call_once(once_, [this] {
      try {
        api_ = static_cast<const Api*>(openPluginModule(module_, [this](void* entry) {
          const Api* api = reinterpret_cast<const Api* (*)()>(entry)();
          return api && ours_(*api) ? api : nullptr;
        }));
      } catch (const Error& e) {
        failure_ = e.what();
      }
    });
    if (!api_) throw Error(failure_);
    return *api_;
  }

 private:
  PluginModule module_;
  bool (*ours_)(const Api&);
  mutable std::once_flag once_;
  mutable const Api* api_ = nullptr;
  mutable std::string failure_;
};

}  // namespace vs
