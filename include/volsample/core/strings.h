// Small string helpers shared by the parsers and the registries' messages.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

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

/// Whether a line of a text table holds only spaces, tabs and carriage returns.
inline bool isBlankLine(std::string_view s) {
  return s.find_first_not_of(" \t\r") == std::string_view::npos;
}

inline bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

/// `s` with each backslash doubled and each line feed as backslash-n (NRRD's
/// key/value rule); with `carriageReturn`, each carriage return as backslash-r
/// too (volsample's NIfTI extension text). A header value stays on one line.
std::string escapeLineBreaks(std::string_view s, bool carriageReturn = false);
/// The inverse of escapeLineBreaks with the same `carriageReturn`; other backslashes stay.
std::string unescapeLineBreaks(std::string_view s, bool carriageReturn = false);

/// One number of a text row (spaces, tabs and a trailing carriage return
/// around it, an optional '+'); false when the field is not a finite number.
bool parseFiniteNumber(std::string_view field, double& value);

/// The lines of a text, with their 1-based numbers, one at a time; a line's
/// trailing carriage return is dropped (CRLF files).
class TextLines {
 public:
  explicit TextLines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++number_;
    return true;
  }
  std::size_t number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0, number_ = 0;
};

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

/// The `name` of every entry of a registry (kernelInfos(), modelInfos(), ...).
template <class Infos>
std::vector<std::string> namesOf(const Infos& infos) {
  std::vector<std::string> out;
  for (const auto& info : infos) out.emplace_back(info.name);
  return out;
}

/// "a (help), b (help) or c (help)" for a registry's entries, each name
/// between `quote`s: the help texts of the CLI and the Python docstrings.
template <class Infos>
std::string choicesOf(const Infos& infos, std::string_view quote = "") {
  std::vector<std::string> items;
  for (const auto& info : infos) {
    std::string item(quote);
    item += std::string_view(info.name);
    item += quote;
    item += " (";
    item += std::string_view(info.help);
    item += ")";
    items.push_back(std::move(item));
  }
  return joinOr(items);
}

}  // namespace vs
