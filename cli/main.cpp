// volsample: the command-line tool on top of the library. Each subcommand
// lives in its own file (commands.h); this file parses and dispatches, and
// turns every error into one "volsample: error: ..." line.
#include <fmt/format.h>
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <new>
#include <vector>

#include "commands.h"
#include "volsample/core/error.h"

#ifdef VOLSAMPLE_JEMALLOC
// jemalloc's options, read at its first allocation (CMakeLists.txt says why
// the CLI links it): transparent huge pages for its extents and metadata.
extern "C" {
// NOLINTNEXTLINE: the name jemalloc looks for.
const char* malloc_conf = "thp:always,metadata_thp:auto";
}
#endif

int main(int argc, char** argv) {
  // A command allocates and frees arrays of a few MiB in turn (a mesh's
  // triangles, their BVH, a scene's objects). glibc would give each its own
  // mapping and return it on free, so every one is faulted in afresh, page by
  // page (about 4 us a page on a virtual machine); kept in the heap, the next
  // array reuses the pages. The same thresholds as a distributed worker's
  // (python/volsample/distributed_worker.py, _tune_malloc); volumes and the
  // arrays of large_allocator.h are mappings of their own either way. (With
  // jemalloc, the release build's allocator, these only tune glibc's unused
  // one; they hold for the sanitizer builds.)
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  CLI::App app{"volsample: alias-free (volume sampled) voxelization of geometric models"};
  // One line per usage error, in the same form as every other error.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return fmt::format("volsample: error: {}\n", e.what());
  });
  app.require_subcommand(1);
  app.set_version_flag("--version", "volsample 0.1.0");

  // In the order of `volsample --help`.
  const std::vector<vs_cli::Subcommand> commands = {
      vs_cli::addVoxelizeCommand(app), vs_cli::addInfoCommand(app),
      vs_cli::addSliceCommand(app),    vs_cli::addTablesCommand(app),
      vs_cli::addMoleculeCommand(app), vs_cli::addRenderCommand(app),
      vs_cli::addAccuracyCommand(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    for (const vs_cli::Subcommand& c : commands)
      if (*c.app) return c.run();
  } catch (const vs::Error& e) {
    std::fprintf(stderr, "volsample: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "volsample: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "volsample: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
