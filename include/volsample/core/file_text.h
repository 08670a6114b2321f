// Whole files as one string: scene files, CSV and XYZ tables, JSON headers.
//
// Contract. The file is read in one go into a string of its size (grown when
// the file turns out longer, e.g. a pipe), never through a stringstream that
// copies a 100 MB scene several times.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace vs {

/// The file's bytes, or nullopt when it cannot be opened (errno says why).
/// Throws vs::Error "PATH: cannot read" when it opens but reading fails (a
/// folder).
std::optional<std::string> tryReadFileText(const std::filesystem::path& path);

/// The same, throwing vs::Error "PATH: cannot open" (or "PATH: cannot open
/// WHAT" when `what` is given, e.g. "scene file") when it cannot be opened,
/// and "PATH: cannot read[ WHAT]" when reading fails.
std::string readFileText(const std::filesystem::path& path, std::string_view what = {});

}  // namespace vs
