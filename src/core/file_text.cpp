#include "volsample/core/file_text.h"

#include <fmt/format.h>

#include <fstream>

#include "volsample/core/error.h"

namespace vs {

namespace {

std::optional<std::string> readOrThrow(const std::filesystem::path& path, std::string_view what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  std::string text(ec ? std::size_t(1) << 16 : std::size_t(size) + 1, '\0');
  std::size_t used = 0;
  while (in.read(text.data() + used, std::streamsize(text.size() - used))) {
    used = text.size();
    text.resize(2 * used);
  }
  if (in.bad())
    throw Error(fmt::format("{}: cannot read{}{}", path.string(), what.empty() ? "" : " ", what));
  text.resize(used + std::size_t(in.gcount()));
  return text;
}

}  // namespace

std::optional<std::string> tryReadFileText(const std::filesystem::path& path) {
  return readOrThrow(path, {});
}

std::string readFileText(const std::filesystem::path& path, std::string_view what) {
  std::optional<std::string> text = readOrThrow(path, what);
  if (!text)
    throw Error(fmt::format("{}: cannot open{}{}", path.string(), what.empty() ? "" : " ", what));
  return std::move(*text);
}

}  // namespace vs
