// The reconstruction filter of Eq. 1: a spherical support of radius R (voxel
// units) with a radial weight h(r), normalized so that a voxel deep inside a
// solid gets density exactly 1, i.e. the integral of h over the ball is 1.
//
// The kernels are one registry, filter.cpp's table (name, help, whether
// sigma applies, weight shape and normalization); kernelInfos() lists it for
// the CLI, Python and the docs, and the default is the paper's (bartlett).
//
// One entry is not a radial weight: `cell`, the box filter of the voxel's own
// cell (partial volumes, docs/PARTIAL_VOLUMES.md). It has no h(r), so no Eq. 1
// table is ever built for it: the voxelizer writes it with its own writer
// (src/voxelize/cell_writer.h), radius and sigma do not apply (they are
// ignored), and Filter::weight() throws for it, so a table built by mistake
// fails loudly instead of giving numbers.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace vs {

enum class Kernel { Bartlett, Box, Gaussian, Cell };

/// One entry of the filter registry: what the CLI, Python and the docs say
/// about a kernel.
struct KernelInfo {
  Kernel kernel;
  std::string_view name;  // as in --filter and the scene's "kernel"
  std::string_view help;  // one line
  bool takesSigma;        // whether "sigma" applies
  bool radial = true;     // a weight h(r) over a ball of radius R (false: the voxel's cell)
};

/// Every kernel, in registry order.
std::span<const KernelInfo> kernelInfos();

std::string_view kernelName(Kernel k);
Kernel parseKernel(std::string_view name);  // throws vs::Error

struct FilterSpec {
  Kernel kernel = Kernel::Bartlett;
  double radius = 3.0;  // voxel units
  double sigma = 0.0;   // voxel units, gaussian only; <= 0 means radius / 2
};

class Filter {
 public:
  /// Validates the spec (radius in (0, 64], finite sigma in (0, ∞)); throws vs::Error.
  explicit Filter(const FilterSpec& spec);

  const FilterSpec& spec() const { return spec_; }
  Kernel kernel() const { return spec_.kernel; }
  double radius() const { return spec_.radius; }
  double sigma() const { return sigma_; }
  /// The kernel's registry entry (name, help, whether sigma applies).
  const KernelInfo& info() const { return *info_; }

  /// The normalized weight h(r) (zero for r > R): ∫_ball h dV = 1. Throws
  /// vs::Error for a kernel that is not radial (`cell`). Inline for the
  /// default kernel, whose tables call it millions of times.
  double weight(double r) const {
    const double R = spec_.radius;
    if (spec_.kernel == Kernel::Bartlett)
      return r > R || r < 0.0 ? 0.0 : norm_ * bartlettShape(r, R);
    return weightByRegistry(r);
  }
  /// The Bartlett kernel's shape, 1 - r/R (the registry's entry uses it too).
  static double bartlettShape(double r, double R) { return 1.0 - r / R; }
  /// Whether this is the voxel's own cell (`cell`), not a radial weight.
  bool isCell() const { return spec_.kernel == Kernel::Cell; }

  /// A short stable key that identifies the filter, for table caches.
  std::string key() const;

 private:
  double weightByRegistry(double r) const;
  FilterSpec spec_;
  double sigma_ = 0.0;
  const KernelInfo* info_ = nullptr;
  double (*shape_)(double r, double R, double sigma) = nullptr;  // the registry's weight shape
  double norm_ = 1.0;  // the constant c in h(r) = c * shape(r)
};

}  // namespace vs
