#include "volsample/filters/filter.h"

#include <fmt/format.h>

#include <array>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/math.h"
#include "volsample/core/registry.h"
#include "volsample/core/strings.h"

namespace vs {

namespace {
// The filter registry: one entry per kernel, in kernelInfos() order. A
// kernel's weight is h(r) = norm(R, σ) * shape(r, R, σ) for r <= R, where
// norm makes ∫_ball h dV = 1.
struct KernelEntry {
  KernelInfo info;
  double (*shape)(double r, double R, double sigma);
  double (*norm)(double R, double sigma);
};

constexpr KernelEntry kKernels[] = {
    {{Kernel::Bartlett, "bartlett", "h(r) ∝ 1 - r/R, the paper's weight (the default)", false},
     [](double r, double R, double) { return Filter::bartlettShape(r, R); },
     // ∫ 4π r² (1 - r/R) dr over [0, R] = π R³ / 3.
     [](double R, double) { return 3.0 / (kPi * R * R * R); }},
    {{Kernel::Box, "box", "h(r) constant over the ball of radius R", false},
     [](double, double, double) { return 1.0; },
     [](double R, double) { return 3.0 / (4.0 * kPi * R * R * R); }},
    {{Kernel::Gaussian, "gaussian", "h(r) ∝ exp(-r²/(2σ²)) truncated at R (sigma, default R/2)",
      true},
     [](double r, double, double sigma) { return std::exp(-r * r / (2.0 * sigma * sigma)); },
     [](double R, double sigma) {
       // No closed form worth trusting for every σ/R: integrate the shell mass.
       const double s2 = 2.0 * sigma * sigma;
       auto shell = [s2](double r) { return 4.0 * kPi * r * r * std::exp(-r * r / s2); };
       const double mass =
           boost::math::quadrature::gauss_kronrod<double, 31>::integrate(shell, 0.0, R, 15, 1e-14);
       return 1.0 / mass;
     }},
    // Not a radial weight: the voxel's own cell (the partial volume). Its
    // shape throws, so an Eq. 1 table built for it by mistake fails loudly.
    {{Kernel::Cell, "cell",
      "the voxel's own cell: the fraction of each cell inside the object (partial volumes; "
      "radius and sigma do not apply)",
      false, false},
     [](double, double, double) -> double {
       throw Error(
           "the cell filter is the voxel's own cell, not a radial weight h(r): it has no Eq. 1 "
           "tables (partial volumes are written by the cell writer)");
     },
     [](double, double) { return 1.0; }},
};

constexpr auto kInfos = [] {
  std::array<KernelInfo, std::size(kKernels)> infos{};
  for (std::size_t i = 0; i < infos.size(); ++i) infos[i] = kKernels[i].info;
  return infos;
}();

const KernelEntry& entry(Kernel k) {
  for (const KernelEntry& e : kKernels)
    if (e.info.kernel == k) return e;
  throw Error(fmt::format("unknown filter kernel {}", int(k)));
}
}  // namespace

std::span<const KernelInfo> kernelInfos() { return kInfos; }

std::string_view kernelName(Kernel k) {
  for (const KernelInfo& info : kInfos)
    if (info.kernel == k) return info.name;
  return "?";
}

Kernel parseKernel(std::string_view name) {
  return findByName(kInfos, name, "filter kernel").kernel;
}

Filter::Filter(const FilterSpec& spec) : spec_(spec) {
  if (!std::isfinite(spec.radius) || spec.radius <= 0.0 || spec.radius > 64.0)
    throw Error(fmt::format("filter radius must be in (0, 64] voxels (got {})", spec.radius));
  if (!std::isfinite(spec.sigma))
    throw Error(fmt::format("filter sigma must be finite (got {})", spec.sigma));
  sigma_ = spec.sigma > 0.0 ? spec.sigma : spec.radius / 2.0;
  const KernelEntry& e = entry(spec.kernel);
  info_ = &e.info;
  shape_ = e.shape;
  norm_ = e.norm(spec.radius, sigma_);
}

double Filter::weightByRegistry(double r) const {
  const double R = spec_.radius;
  if (!info_->radial) return shape_(r, R, sigma_);  // throws: the cell has no h(r)
  if (r > R || r < 0.0) return 0.0;
  return norm_ * shape_(r, R, sigma_);
}

std::string Filter::key() const {
  return fmt::format("{}:{:.17g}:{:.17g}", kernelName(spec_.kernel), spec_.radius,
                     info_->takesSigma ? sigma_ : 0.0);
}

}  // namespace vs
