// Small string helpers shared by the parsers and the registries' messages.
#pragma once

#include <algorithm>
#include <cctype>
#include <span>
#include <string>
#include <string_view>

namespace vs {

/// ASCII lower case (file extensions, enum names).
inline std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

/// `s` without leading and trailing ASCII white space.
inline std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

inline bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

/// "a, b or c" (one name: "a"; two: "a or b"): the lists of error messages
/// ("expected bartlett, box or gaussian"), built from a registry's names.
template <typename Names>
std::string joinOr(const Names& names, std::string_view last = " or ") {
  std::string out;
  const std::size_t n = std::size(names);
  std::size_t i = 0;
  for (const auto& name : names) {
    if (i > 0) out += (i + 1 == n) ? std::string(last) : std::string(", ");
    out += std::string_view(name);
    ++i;
  }
  return out;
}

}  // namespace vs
