// A precomputed 1D density profile: the paper's lookup table (Fig. 2).
//
// Samples f on a uniform grid over [x0, x1] and answers by linear
// interpolation; outside the range it returns the end values (1 deep inside,
// 0 far outside). Each table carries its own numerical error bound, the sum
// of the quadrature error reported for its samples and the interpolation error
// measured against direct evaluation at interval midpoints.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace vs {

class DensityTable {
 public:
  /// A sample function returns the value and writes its own error estimate.
  using SampleFn = std::function<double(double x, double* error)>;

  DensityTable() = default;
  /// Builds n >= 2 samples of f over [x0, x1]. `midpointChecks` intervals
  /// (spread evenly) are verified against direct evaluation to measure the
  /// interpolation error.
  DensityTable(std::string name, double x0, double x1, int n, const SampleFn& f,
               int midpointChecks = 64);

  float operator()(double x) const {
    double u = (x - x0_) * invDx_;
    if (u <= 0.0) return values_.front();
    if (u >= last_) return values_.back();
    const int i = static_cast<int>(u);
    const float t = static_cast<float>(u - i);
    return values_[i] + t * (values_[i + 1] - values_[i]);
  }

  const std::string& name() const { return name_; }
  double x0() const { return x0_; }
  double x1() const { return x1_; }
  int size() const { return static_cast<int>(values_.size()); }
  const std::vector<float>& values() const { return values_; }
  /// Bound on |table(x) - f(x)| over the range, in density units.
  double maxError() const { return quadratureError_ + interpolationError_ + floatError_; }
  double quadratureError() const { return quadratureError_; }
  double interpolationError() const { return interpolationError_; }

  /// A copy whose values pass through g (e.g. the paper model's normalization).
  DensityTable mapped(const std::function<double(double)>& g, std::string name) const;

 private:
  std::string name_;
  double x0_ = 0.0, x1_ = 1.0, invDx_ = 1.0, last_ = 1.0;
  std::vector<float> values_;
  double quadratureError_ = 0.0, interpolationError_ = 0.0, floatError_ = 0.0;
};

}  // namespace vs
