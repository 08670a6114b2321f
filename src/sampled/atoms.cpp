#include "volsample/sampled/atoms.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <sstream>

#include "volsample/core/error.h"
#include "volsample/core/file_text.h"
#include "volsample/core/strings.h"

namespace vs {

namespace {

// Van der Waals radii, angstroms: Bondi 1964; Ca and Fe from Mantina 2009.
constexpr Element kElements[] = {
    {"H", 1, 1.20},   {"HE", 2, 1.40},  {"LI", 3, 1.82},  {"C", 6, 1.70},   {"N", 7, 1.55},
    {"O", 8, 1.52},   {"F", 9, 1.47},   {"NE", 10, 1.54}, {"NA", 11, 2.27}, {"MG", 12, 1.73},
    {"SI", 14, 2.10}, {"P", 15, 1.80},  {"S", 16, 1.80},  {"CL", 17, 1.75}, {"AR", 18, 1.88},
    {"K", 19, 2.75},  {"CA", 20, 2.31}, {"FE", 26, 1.94}, {"NI", 28, 1.63}, {"CU", 29, 1.40},
    {"ZN", 30, 1.39}, {"GA", 31, 1.87}, {"AS", 33, 1.85}, {"SE", 34, 1.90}, {"BR", 35, 1.85},
    {"KR", 36, 2.02}, {"PD", 46, 1.63}, {"AG", 47, 1.72}, {"CD", 48, 1.58}, {"IN", 49, 1.93},
    {"SN", 50, 2.17}, {"TE", 52, 2.06}, {"I", 53, 1.98},  {"XE", 54, 2.16}, {"PT", 78, 1.75},
    {"AU", 79, 1.66}, {"HG", 80, 1.55}, {"TL", 81, 1.96}, {"PB", 82, 2.02}, {"U", 92, 1.86}};

std::string upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

const Element* findElement(std::string_view symbol) {
  const std::string s = upper(symbol);
  for (const Element& e : kElements)
    if (s == e.symbol) return &e;
  return nullptr;
}

std::vector<Atom> readXyzAtoms(const std::string& path,
                               const std::function<void(const Atom&)>& check) {
  const std::string text = readFileText(path);
  TextLines lines(text);
  std::string_view line;
  long long count = -1;
  if (!lines.next(line) || !(std::istringstream(std::string(line)) >> count) || count <= 0)
    throw Error(fmt::format("{}:1: expected a positive atom count", path));
  lines.next(line);  // comment
  std::vector<Atom> atoms;
  while (lines.next(line)) {
    if (isBlankLine(line)) continue;
    std::array<std::string_view, 4> f;
    std::size_t n = 0, p = 0;
    while (n < 4) {
      p = line.find_first_not_of(" \t", p);
      if (p == std::string_view::npos) break;
      const std::size_t e = std::min(line.find_first_of(" \t", p), line.size());
      f[n++] = line.substr(p, e - p);
      p = e;
    }
    Atom a;
    if (n < 4 || !parseFiniteNumber(f[1], a.position.x) || !parseFiniteNumber(f[2], a.position.y) ||
        !parseFiniteNumber(f[3], a.position.z))
      throw Error(fmt::format("{}:{}: expected 'element x y z', got '{}'", path, lines.number(),
                              std::string(line)));
    a.element = std::string(f[0]);
    a.line = lines.number();
    if (check) check(a);
    atoms.push_back(std::move(a));
  }
  if (static_cast<long long>(atoms.size()) != count)
    throw Error(fmt::format("{}: the header says {} atoms but the file lists {}", path, count,
                            atoms.size()));
  return atoms;
}

}  // namespace vs
