// Optional parts of the library that live in modules opened on first use
// (dlopen), so that a process pays their libraries' dynamic loading only when
// it needs them: libvolsample_vdb.so (OpenVDB, io/vdb.h) and
// libvolsample_assimp.so (mesh formats other than OFF, mesh/mesh.h).
#pragma once

#include <functional>
#include <string>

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

}  // namespace vs
