// Header-string escaping shared by the NRRD and NIfTI writers (core/strings.h).
#include "volsample/core/strings.h"

#include <charconv>
#include <cmath>

namespace vs {

std::string escapeLineBreaks(std::string_view s, bool carriageReturn) {
  std::string out;
  for (char c : s) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '\n')
      out += "\\n";
    else if (c == '\r' && carriageReturn)
      out += "\\r";
    else
      out += c;
  }
  return out;
}

std::string unescapeLineBreaks(std::string_view s, bool carriageReturn) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char next = i + 1 < s.size() ? s[i + 1] : '\0';
    if (s[i] == '\\' && (next == 'n' || next == '\\' || (carriageReturn && next == 'r'))) {
      out += next == 'n' ? '\n' : next == 'r' ? '\r' : '\\';
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

bool parseFiniteNumber(std::string_view f, double& v) {
  while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
  while (!f.empty() && (f.back() == ' ' || f.back() == '\t' || f.back() == '\r'))
    f.remove_suffix(1);
  if (!f.empty() && f.front() == '+') f.remove_prefix(1);
  const auto r = std::from_chars(f.data(), f.data() + f.size(), v);
  return r.ec == std::errc() && r.ptr == f.data() + f.size() && std::isfinite(v);
}

}  // namespace vs
