// The on-disk cache of Eq. 1 tables (table_cache.h).
#include "volsample/filters/table_cache.h"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string_view>
#include <system_error>

#include "binary_fields.h"
#include "volsample_table_fingerprint.h"  // generated: VOLSAMPLE_TABLE_FINGERPRINT

namespace vs::table_cache {

namespace fs = std::filesystem;
using binary_fields::put;
using binary_fields::take;

namespace {

constexpr std::string_view kMagic = "VSTABLE1";

std::uint64_t fnv1a(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

// The key as stored: what computes the values, then the table's own key.
std::string fullKey(const std::string& key) {
  return fmt::format("{}|{}|{}", VOLSAMPLE_TABLE_FINGERPRINT, __VERSION__, key);
}

}  // namespace

fs::path folder() {
  if (const char* env = std::getenv("VOLSAMPLE_TABLE_CACHE"); env && *env) {
    const std::string_view v(env);
    if (v == "off" || v == "0") return {};
    return fs::path(env);
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg && xdg[0] == '/')
    return fs::path(xdg) / "volsample";
  if (const char* home = std::getenv("HOME"); home && *home)
    return fs::path(home) / ".cache" / "volsample";
  return {};
}

fs::path fileFor(const fs::path& dir, const std::string& key) {
  return dir / "tables" / fmt::format("{:016x}.table", fnv1a(fullKey(key)));
}

bool load(const fs::path& dir, const std::string& key, DensityTable* out) {
  if (dir.empty()) return false;
  std::ifstream in(fileFor(dir, key), std::ios::binary);
  if (!in) return false;
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string_view rest(bytes);
  // magic, key size, key, payload size, payload, checksum of all before it
  std::uint64_t sum = 0;
  if (rest.size() < kMagic.size() + sizeof sum || rest.substr(0, kMagic.size()) != kMagic)
    return false;
  std::memcpy(&sum, bytes.data() + bytes.size() - sizeof sum, sizeof sum);
  if (sum != fnv1a(rest.substr(0, rest.size() - sizeof sum))) return false;
  rest = rest.substr(kMagic.size(), rest.size() - kMagic.size() - sizeof sum);
  std::uint64_t keySize = 0, payloadSize = 0;
  const std::string want = fullKey(key);
  if (!take(rest, keySize) || keySize != want.size() || rest.substr(0, keySize) != want)
    return false;
  rest.remove_prefix(keySize);
  if (!take(rest, payloadSize) || payloadSize != rest.size()) return false;
  return DensityTable::parse(rest, out);
}

void store(const fs::path& dir, const std::string& key, const DensityTable& table) {
  if (dir.empty()) return;
  try {
    const fs::path file = fileFor(dir, key);
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec) return;
    std::string bytes(kMagic);
    const std::string k = fullKey(key), payload = table.serialize();
    put(bytes, std::uint64_t(k.size()));
    bytes += k;
    put(bytes, std::uint64_t(payload.size()));
    bytes += payload;
    put(bytes, fnv1a(bytes));
    // A name no other process or thread uses, then one rename.
    static std::atomic<unsigned> counter{0};
    const fs::path temp =
        file.parent_path() /
        fmt::format(".{}.{}.{}.tmp", file.filename().string(), ::getpid(), counter++);
    {
      std::ofstream out(temp, std::ios::binary | std::ios::trunc);
      out.write(bytes.data(), std::streamsize(bytes.size()));
      out.close();
      if (!out) {
        fs::remove(temp, ec);
        return;
      }
    }
    fs::rename(temp, file, ec);
    if (ec) fs::remove(temp, ec);
  } catch (const std::exception&) {
    // A cache that cannot be written is no cache, never an error.
  }
}

DensityTable loadOrBuild(const std::string& key, const std::function<DensityTable()>& build) {
  const fs::path dir = folder();
  DensityTable t;
  if (load(dir, key, &t)) return t;
  t = build();
  store(dir, key, t);
  return t;
}

}  // namespace vs::table_cache
