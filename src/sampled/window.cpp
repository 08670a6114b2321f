#include "volsample/sampled/window.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "volsample/core/error.h"

namespace vs {

namespace {

// The p-th percentile (0..100) of v, linear between order statistics; v is
// reordered. nth_element on a copy keeps this O(n) and deterministic.
double percentile(std::vector<float>& v, double p) {
  const double pos = p / 100.0 * double(v.size() - 1);
  const std::size_t k = static_cast<std::size_t>(std::floor(pos));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  const double lo = v[k];
  if (k + 1 >= v.size()) return lo;
  const double hi = *std::min_element(v.begin() + long(k) + 1, v.end());
  return lo + (pos - double(k)) * (hi - lo);
}

}  // namespace

std::pair<double, double> resolveWindow(const WindowSpec& spec, const float* values,
                                        std::size_t count) {
  double lo = 0.0, hi = 1.0;
  switch (spec.kind) {
    case WindowSpec::Kind::Auto: {
      if (count == 0) break;
      const auto [mn, mx] = std::minmax_element(values, values + count);
      if (*mn >= 0.0f && *mx <= 1.0f) break;  // already densities
      lo = *mn, hi = *mx;
      if (!(hi > lo))
        throw Error(
            fmt::format("window: the data are constant ({:g}); give \"window\": [lo, hi]", lo));
      break;
    }
    case WindowSpec::Kind::Range:
      lo = spec.a, hi = spec.b;
      if (!(hi > lo))
        throw Error(fmt::format("window: hi must exceed lo (got [{:g}, {:g}])", lo, hi));
      break;
    case WindowSpec::Kind::LevelWidth:
      if (!(spec.b > 0.0))
        throw Error(fmt::format("window.width: must be positive (got {:g})", spec.b));
      lo = spec.a - 0.5 * spec.b, hi = spec.a + 0.5 * spec.b;
      break;
    case WindowSpec::Kind::Percentiles: {
      if (!(spec.a >= 0.0 && spec.b <= 100.0 && spec.a < spec.b))
        throw Error(fmt::format("window.percentiles: need 0 <= p0 < p1 <= 100 (got [{:g}, {:g}])",
                                spec.a, spec.b));
      std::vector<float> v;
      v.reserve(count);
      for (std::size_t i = 0; i < count; ++i)
        if (!spec.ignoreZero || values[i] != 0.0f) v.push_back(values[i]);
      if (v.empty()) throw Error("window.percentiles: no samples to take percentiles of");
      lo = percentile(v, spec.a);
      hi = percentile(v, spec.b);
      if (!(hi > lo))
        throw Error(fmt::format(
            "window.percentiles: percentiles {:g} and {:g} are both {:g}; widen them or give "
            "\"window\": [lo, hi]",
            spec.a, spec.b, lo));
      break;
    }
  }
  return {lo, hi};
}

void applyWindow(double lo, double hi, float* values, std::size_t count) {
  const double inv = 1.0 / (hi - lo);
  for (std::size_t i = 0; i < count; ++i) {
    const double d = (double(values[i]) - lo) * inv;
    values[i] = static_cast<float>(d < 0.0 ? 0.0 : (d > 1.0 ? 1.0 : d));
  }
}

std::string describeWindow(const WindowSpec& spec) {
  switch (spec.kind) {
    case WindowSpec::Kind::Auto:
      return "auto";
    case WindowSpec::Kind::Range:
      return fmt::format("[{:g}, {:g}]", spec.a, spec.b);
    case WindowSpec::Kind::LevelWidth:
      return fmt::format("level {:g} width {:g}", spec.a, spec.b);
    case WindowSpec::Kind::Percentiles:
      return fmt::format("percentiles {:g}..{:g}{}", spec.a, spec.b,
                         spec.ignoreZero ? " (non-zero samples)" : "");
  }
  return "?";
}

}  // namespace vs
