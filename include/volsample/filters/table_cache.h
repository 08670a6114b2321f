// The on-disk cache of Eq. 1 tables (issue 19: start-up), used by Eq1Tables.
//
// A table that takes long to build (the paper model's edge, corner and plate
// tables integrate Eq. 1 numerically: 0.1 s a process) is stored after its
// first build, one file per table, and read back by later processes bit for
// bit (DensityTable::serialize). Guarantees:
//   - the key of a file is the table's key (filter and parameters) plus a
//     fingerprint of the sources that compute tables and of the compiler
//     (generated at build time), so a changed integrator,
//     filter or compiler never reads an old value; the whole key is stored in
//     the file and compared, so a hash collision is not a hit;
//   - a file is written under a temporary name in the same folder and renamed
//     when complete, so concurrent processes see a whole file or none;
//   - a truncated, corrupt (checksum) or foreign file is ignored and replaced;
//     no cache problem (unwritable folder, full disk) is ever an error.
// The folder: $VOLSAMPLE_TABLE_CACHE ("off" or "0" disables the cache), else
// $XDG_CACHE_HOME/volsample, else $HOME/.cache/volsample.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "volsample/filters/density_table.h"

namespace vs::table_cache {

/// The cache folder from the environment; empty when there is none.
std::filesystem::path folder();

/// The file that holds `key` under `folder`.
std::filesystem::path fileFor(const std::filesystem::path& folder, const std::string& key);

/// Reads the table of `key`; false (and *out untouched) for a missing,
/// unreadable, corrupt or foreign file.
bool load(const std::filesystem::path& folder, const std::string& key, DensityTable* out);

/// Stores the table of `key` (temporary file, then rename). Never throws.
void store(const std::filesystem::path& folder, const std::string& key, const DensityTable& table);

/// load() from folder(), else build() and store().
DensityTable loadOrBuild(const std::string& key, const std::function<DensityTable()>& build);

}  // namespace vs::table_cache
