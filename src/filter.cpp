#include "volsample/filter.h"

#include <fmt/format.h>

#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>

#include "volsample/error.h"
#include "volsample/math.h"

namespace vs {

std::string_view kernelName(Kernel k) {
  switch (k) {
    case Kernel::Bartlett:
      return "bartlett";
    case Kernel::Box:
      return "box";
    case Kernel::Gaussian:
      return "gaussian";
  }
  return "?";
}

Kernel parseKernel(std::string_view name) {
  if (name == "bartlett") return Kernel::Bartlett;
  if (name == "box") return Kernel::Box;
  if (name == "gaussian") return Kernel::Gaussian;
  throw Error(fmt::format("unknown filter kernel '{}' (expected bartlett, box or gaussian)", name));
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
