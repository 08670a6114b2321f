// Fixed-size values appended to and read back from a byte string, in the
// host's byte order: the table cache's files (table_cache.cpp) and the tables
// it stores (DensityTable::serialize/parse) share this one encoding.
#pragma once

#include <cstring>
#include <string>
#include <string_view>

namespace vs::binary_fields {

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

/// Reads one T from the front of `in` and drops it; false (and `in` kept)
/// when fewer than sizeof(T) bytes are left.
template <class T>
bool take(std::string_view& in, T& v) {
  if (in.size() < sizeof v) return false;
  std::memcpy(&v, in.data(), sizeof v);
  in.remove_prefix(sizeof v);
  return true;
}

}  // namespace vs::binary_fields
