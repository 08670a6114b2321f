// Shared by the libFuzzer targets (one per parser; docs/RELIABILITY.md).
//
// Every target feeds one input to one parser and accepts exactly two
// outcomes: a result, or a vs::Error (the one-line message the CLI prints).
// Anything else (a crash, another exception, a sanitizer report, a leak, a
// timeout, an allocation over libFuzzer's -malloc_limit_mb) is a finding.
//
// The library's own resource limit (vs::setMemoryLimit) is set low, so that a
// header asking for gigabytes is refused as on a small machine; the harness
// itself never filters inputs.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "volsample/core/error.h"
#include "volsample/core/volume.h"

namespace vs::fuzz {

/// Volumes and meshes above this are refused by the library (checkAllocation).
constexpr std::uint64_t kMemoryLimit = std::uint64_t(256) << 20;

/// A private directory for this fuzzing process, removed at exit.
inline const std::filesystem::path& workDir() {
  static const std::filesystem::path dir = [] {
    std::string tmpl = (std::filesystem::temp_directory_path() / "volsample-fuzz-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) std::abort();
    vs::setMemoryLimit(kMemoryLimit);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(workDir(), ec);
    });
    return std::filesystem::path(tmpl);
  }();
  return dir;
}

/// Writes the fuzz input to workDir()/name and returns its path.
inline std::string writeInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path p = workDir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  out.close();
  if (!out) std::abort();
  return p.string();
}

/// Runs f(); a vs::Error is an accepted outcome, anything else escapes.
template <class F>
void expectResultOrError(F&& f) {
  try {
    f();
  } catch (const vs::Error&) {
  }
}

}  // namespace vs::fuzz
