#include "volsample/filters/density_table.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "binary_fields.h"

namespace vs {

namespace {
// Samples per task of a table build: a few microseconds of work for the
// cheapest profiles, small enough to spread a bunch of costly ones.
constexpr int kSamplesPerTask = 8;
}  // namespace

DensityTable::DensityTable(std::string name, double x0, double x1, int n, const SampleFn& f,
                           int midpointChecks)
    : name_(std::move(name)), x0_(x0), x1_(x1) {
  n = std::max(n, 2);
  const double dx = (x1 - x0) / (n - 1);
  invDx_ = 1.0 / dx;
  last_ = n - 1;
  values_.resize(n);
  // Interpolation error, measured where it is largest for a smooth profile:
  // midpoints. Their direct values are computed with the samples.
  const int checks = std::min(midpointChecks, n - 1);
  auto checkedInterval = [&](int c) {
    return static_cast<int>((static_cast<long long>(c) * (n - 1)) / checks);
  };
  std::vector<double> exact(n), errors(n), direct(checks);
  // Samples are independent, so they are computed in parallel; the result does
  // not depend on the thread count (each value is one call of f, and the
  // errors are maxima). Isolated: a thread waiting here takes no unrelated
  // task, which could ask for a table being built (Eq1Tables' call_once).
  // The costly samples bunch together (the line marginal's shortest chords,
  // a few dozen of its first samples, are nearly all of its time), so the
  // range is cut into small fixed chunks that idle threads take one by one:
  // TBB's default partitioner left one thread with the whole bunch.
  // The first sample is computed alone: a table that it reads (the line
  // marginal, the integrators) is then built by all threads, not by one
  // while the others wait in its call_once.
  exact[0] = f(x0, &errors[0]);
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(1, n + checks, kSamplesPerTask),
        [&](const tbb::blocked_range<int>& range) {
          for (int k = range.begin(); k != range.end(); ++k) {
            if (k < n) {
              exact[k] = f(x0 + dx * k, &errors[k]);
            } else {
              double err = 0.0;
              direct[k - n] = f(x0 + dx * (checkedInterval(k - n) + 0.5), &err);
            }
          }
        },
        tbb::simple_partitioner());
  });
  for (int i = 0; i < n; ++i) {
    values_[i] = static_cast<float>(exact[i]);
    quadratureError_ = std::max(quadratureError_, errors[i]);
    floatError_ = std::max(floatError_, std::abs(double(values_[i]) - exact[i]));
  }
  for (int c = 0; c < checks; ++c) {
    const int i = checkedInterval(c);
    const double lin = 0.5 * (exact[i] + exact[i + 1]);
    interpolationError_ = std::max(interpolationError_, std::abs(direct[c] - lin));
  }
}

DensityTable DensityTable::mapped(const std::function<double(double)>& g, std::string name) const {
  DensityTable t = *this;
  t.name_ = std::move(name);
  for (float& v : t.values_) v = static_cast<float>(g(v));
  return t;
}

using binary_fields::put;
using binary_fields::take;

std::string DensityTable::serialize() const {
  std::string out;
  put(out, std::uint64_t(name_.size()));
  out += name_;
  for (double d : {x0_, x1_, invDx_, last_, quadratureError_, interpolationError_, floatError_})
    put(out, d);
  put(out, std::uint64_t(values_.size()));
  out.append(reinterpret_cast<const char*>(values_.data()), values_.size() * sizeof(float));
  return out;
}

bool DensityTable::parse(std::string_view in, DensityTable* out) {
  DensityTable t;
  std::uint64_t nameSize = 0, n = 0;
  if (!take(in, nameSize) || nameSize > in.size()) return false;
  t.name_.assign(in.substr(0, nameSize));
  in.remove_prefix(nameSize);
  for (double* d : {&t.x0_, &t.x1_, &t.invDx_, &t.last_, &t.quadratureError_,
                    &t.interpolationError_, &t.floatError_})
    if (!take(in, *d) || !std::isfinite(*d)) return false;
  if (!take(in, n) || n < 2 || in.size() != n * sizeof(float) || t.last_ != double(n - 1))
    return false;
  t.values_.resize(n);
  std::memcpy(t.values_.data(), in.data(), in.size());
  *out = std::move(t);
  return true;
}

struct DensityTable2D::Rows {
  SampleFn f;
  std::vector<float> values;                           // n x n, row j at j * n
  std::vector<double> errors;                          // the samples' quadrature errors
  std::unique_ptr<std::atomic<const float*>[]> ready;  // row j's values, once built
  std::mutex mutex;                                    // held while a row is built
  int built = 0;
  std::once_flag errorsOnce;
  double quadratureError = 0.0, interpolationError = 0.0;
};

DensityTable2D::DensityTable2D(std::string name, double x0, double x1, int n, SampleFn f)
    : name_(std::move(name)), x0_(x0), n_(std::max(n, 2)), rows_(std::make_shared<Rows>()) {
  dx_ = (x1 - x0) / (n_ - 1);
  invDx_ = 1.0 / dx_;
  const std::size_t size = static_cast<std::size_t>(n_) * n_;
  rows_->f = std::move(f);
  rows_->values.resize(size);
  rows_->errors.resize(size);
  rows_->ready = std::make_unique<std::atomic<const float*>[]>(n_);
  for (int j = 0; j < n_; ++j) rows_->ready[j].store(nullptr, std::memory_order_relaxed);
  ready_ = rows_->ready.get();
}

const float* DensityTable2D::buildRow(int j) const {
  Rows& r = *rows_;
  // One lock for all rows: a row is ~n evaluations, and a scene reads a few.
  std::lock_guard lock(r.mutex);
  if (const float* done = r.ready[j].load(std::memory_order_relaxed)) return done;
  const std::size_t k0 = static_cast<std::size_t>(j) * n_;
  // The samples of a row are independent, so they are computed in parallel
  // (isolated, as in DensityTable: a waiting thread takes no unrelated task).
  // The first sample alone, as in DensityTable: tables it reads are built
  // before the others start.
  const auto sample = [&](int i) {
    r.values[k0 + i] = static_cast<float>(r.f(x0_ + dx_ * i, x0_ + dx_ * j, &r.errors[k0 + i]));
  };
  sample(0);
  tbb::this_task_arena::isolate([&] { tbb::parallel_for(1, n_, sample); });
  ++r.built;
  r.ready[j].store(&r.values[k0], std::memory_order_release);
  return &r.values[k0];
}

int DensityTable2D::rowsBuilt() const {
  std::lock_guard lock(rows_->mutex);
  return rows_->built;
}

void DensityTable2D::measureErrors() const {
  Rows& r = *rows_;
  std::call_once(r.errorsOnce, [&] {
    for (int j = 0; j < n_; ++j) row(j);  // each row's samples in parallel
    for (double e : r.errors) r.quadratureError = std::max(r.quadratureError, e);
    // Interpolation error at cell centres along the diagonal and one off-diagonal line.
    for (int c = 0; c + 1 < n_; c += std::max(1, n_ / 32)) {
      for (int rw : {c, (c + n_ / 3) % (n_ - 1)}) {
        const double x = x0_ + dx_ * (c + 0.5), y = x0_ + dx_ * (rw + 0.5);
        double e = 0.0;
        r.interpolationError =
            std::max(r.interpolationError, std::abs(r.f(x, y, &e) - (*this)(x, y)));
      }
    }
  });
}

double DensityTable2D::quadratureError() const {
  if (!rows_) return 0.0;
  measureErrors();
  return rows_->quadratureError;
}

double DensityTable2D::interpolationError() const {
  if (!rows_) return 0.0;
  measureErrors();
  return rows_->interpolationError;
}

}  // namespace vs
