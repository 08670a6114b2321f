#include "volsample/filters/filter.h"

#include <fmt/format.h>

#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/math.h"
#include "volsample/core/strings.h"

namespace vs {

namespace {
constexpr KernelInfo kKernels[] = {
    {Kernel::Bartlett, "bartlett", "h(r) ∝ 1 - r/R, the paper's weight (the default)", false},
    {Kernel::Box, "box", "h(r) constant over the ball of radius R", false},
    {Kernel::Gaussian, "gaussian", "h(r) ∝ exp(-r²/(2σ²)) truncated at R (sigma, default R/2)",
     true},
};
}  // namespace

std::span<const KernelInfo> kernelInfos() { return kKernels; }

std::string_view kernelName(Kernel k) {
  for (const KernelInfo& info : kKernels)
    if (info.kernel == k) return info.name;
  return "?";
}

Kernel parseKernel(std::string_view name) {
  std::vector<std::string_view> names;
  for (const KernelInfo& info : kKernels) {
    if (info.name == name) return info.kernel;
    names.push_back(info.name);
  }
  throw Error(fmt::format("unknown filter kernel '{}' (expected {})", name, joinOr(names)));
}

Filter::Filter(const FilterSpec& spec) : spec_(spec) {
  if (!std::isfinite(spec.radius) || spec.radius <= 0.0 || spec.radius > 64.0)
    throw Error(fmt::format("filter radius must be in (0, 64] voxels (got {})", spec.radius));
  if (!std::isfinite(spec.sigma))
    throw Error(fmt::format("filter sigma must be finite (got {})", spec.sigma));
  sigma_ = spec.sigma > 0.0 ? spec.sigma : spec.radius / 2.0;
  const double R = spec.radius;
  switch (spec.kernel) {
    case Kernel::Bartlett:
      // ∫ 4π r² (1 - r/R) dr over [0, R] = π R³ / 3.
      norm_ = 3.0 / (kPi * R * R * R);
      break;
    case Kernel::Box:
      norm_ = 3.0 / (4.0 * kPi * R * R * R);
      break;
    case Kernel::Gaussian: {
      // No closed form worth trusting for every σ/R: integrate the shell mass.
      const double s2 = 2.0 * sigma_ * sigma_;
      auto shell = [s2](double r) { return 4.0 * kPi * r * r * std::exp(-r * r / s2); };
      const double mass =
          boost::math::quadrature::gauss_kronrod<double, 31>::integrate(shell, 0.0, R, 15, 1e-14);
      norm_ = 1.0 / mass;
      break;
    }
  }
}

double Filter::weight(double r) const {
  const double R = spec_.radius;
  if (r > R || r < 0.0) return 0.0;
  switch (spec_.kernel) {
    case Kernel::Bartlett:
      return norm_ * (1.0 - r / R);
    case Kernel::Box:
      return norm_;
    case Kernel::Gaussian:
      return norm_ * std::exp(-r * r / (2.0 * sigma_ * sigma_));
  }
  return 0.0;
}

std::string Filter::key() const {
  return fmt::format("{}:{:.17g}:{:.17g}", kernelName(spec_.kernel), spec_.radius,
                     spec_.kernel == Kernel::Gaussian ? sigma_ : 0.0);
}

}  // namespace vs
