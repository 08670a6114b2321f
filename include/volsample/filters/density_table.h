// A precomputed 1D density profile: the paper's lookup table (Fig. 2).
//
// Samples f on a uniform grid over [x0, x1] and answers by linear
// interpolation; outside the range it returns the end values (1 deep inside,
// 0 far outside). Each table carries its own numerical error bound, the sum
// of the quadrature error reported for its samples and the interpolation error
// measured against direct evaluation at interval midpoints.
#pragma once

#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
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

  /// The whole state as bytes (filters/table_cache.h stores them), and back:
  /// parse(serialize()) equals the table bit for bit; parse returns false,
  /// leaving *out alone, for bytes that are not one table (sizes, ranges).
  std::string serialize() const;
  static bool parse(std::string_view bytes, DensityTable* out);

 private:
  std::string name_;
  double x0_ = 0.0, x1_ = 1.0, invDx_ = 1.0, last_ = 1.0;
  std::vector<float> values_;
  double quadratureError_ = 0.0, interpolationError_ = 0.0, floatError_ = 0.0;
};

/// A 2D profile on a uniform n x n grid over [x0, x1]², bilinear, with
/// arguments clamped to the range (the profile is constant beyond it).
///
/// Built lazily a row at a time: a lookup computes the (at most two) rows it
/// reads the first time they are read (thread-safe, once each), so a scene
/// that sees a few edges pays for a few rows, not n² samples. Each sample is
/// the same call of f as a whole build makes, so the values do not depend on
/// which rows were read first or by how many threads. The error figures need
/// every sample: asking for one builds the remaining rows.
class DensityTable2D {
 public:
  using SampleFn = std::function<double(double x, double y, double* error)>;
  DensityTable2D() = default;
  /// Keeps f (and what it refers to) for the rows built later.
  DensityTable2D(std::string name, double x0, double x1, int n, SampleFn f);

  float operator()(double x, double y) const {
    const double last = n_ - 1;
    const double u = std::clamp((x - x0_) * invDx_, 0.0, last);
    const double v = std::clamp((y - x0_) * invDx_, 0.0, last);
    const int i = std::min(static_cast<int>(u), n_ - 2), j = std::min(static_cast<int>(v), n_ - 2);
    const float fu = static_cast<float>(u - i), fv = static_cast<float>(v - j);
    const float* r0 = row(j);
    const float* r1 = row(j + 1);
    const float a = r0[i] + fu * (r0[i + 1] - r0[i]);
    const float b = r1[i] + fu * (r1[i + 1] - r1[i]);
    return a + fv * (b - a);
  }

  const std::string& name() const { return name_; }
  int size() const { return n_; }
  double maxError() const { return quadratureError() + interpolationError(); }
  double quadratureError() const;
  double interpolationError() const;
  /// Rows computed so far (for tests and diagnostics).
  int rowsBuilt() const;

 private:
  struct Rows;
  const float* row(int j) const {
    const float* r = ready_[j].load(std::memory_order_acquire);
    return r ? r : buildRow(j);
  }
  const float* buildRow(int j) const;
  void measureErrors() const;

  std::string name_;
  double x0_ = 0.0, invDx_ = 1.0, dx_ = 1.0;
  int n_ = 0;
  std::shared_ptr<Rows> rows_;                  // shared by copies; values are immutable once built
  std::atomic<const float*>* ready_ = nullptr;  // rows_'s, per row: its values once built
};

}  // namespace vs
