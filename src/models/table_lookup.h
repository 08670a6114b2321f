// The models' table lookups: the branch-free copy of a DensityTable that the
// inlined loops read (Lookup), and the tables a leaf reads, shared between
// leaves with the same ones (TableSet, sharedTableSet).
#pragma once

#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "volsample/filters/density_table.h"
#include "volsample/filters/eq1_tables.h"
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vs {

// DensityTable::operator() without its two early returns, for the inlined
// band loops: the argument is clamped to the table instead, and a copy of the
// last sample pads the last interval, so the loop has no data-dependent
// branch (a band row crosses the table's range twice, which mispredicts).
// Clamping gives the end values exactly (the interpolation weight is then 0),
// so the values are DensityTable's bit for bit; sameAs() checks that at build
// time, and a table that differs (if DensityTable's lookup ever changes) is
// simply not used (see buildNode).
class Lookup {
 public:
  explicit Lookup(const DensityTable& t)
      : x0_(t.x0()), invDx_(1.0 / ((t.x1() - t.x0()) / (t.size() - 1))), last_(t.size() - 1) {
    v_ = t.values();
    v_.push_back(v_.back());
  }

  float operator()(double x) const {
    double u = (x - x0_) * invDx_;
    u = u > 0.0 ? u : 0.0;
    u = u < last_ ? u : last_;
    const int i = static_cast<int>(u);
    const float t = static_cast<float>(u - i);
    return v_[i] + t * (v_[i + 1] - v_[i]);
  }

  /// out[i] = (*this)(static_cast<float>(sd[i]) * inv), i < n: the distance
  /// model's lookups, two per instruction where SSE2 is available, each lane
  /// the scalar expression's operations (maxpd / minpd are the two ?: clamps,
  /// NaN included), so the values are the same.
  void scaledRun(const double* sd, float inv, int n, float* out) const {
    int i = 0;
#if defined(__SSE2__)
    const __m128 invv = _mm_set1_ps(inv);
    const __m128d x0 = _mm_set1_pd(x0_), invDx = _mm_set1_pd(invDx_), last = _mm_set1_pd(last_),
                  zero = _mm_setzero_pd();
    const float* v = v_.data();
    for (; i + 2 <= n; i += 2) {
      const __m128 f = _mm_mul_ps(_mm_cvtpd_ps(_mm_loadu_pd(sd + i)), invv);
      __m128d u = _mm_mul_pd(_mm_sub_pd(_mm_cvtps_pd(f), x0), invDx);
      u = _mm_min_pd(_mm_max_pd(u, zero), last);
      const __m128i k = _mm_cvttpd_epi32(u);
      const __m128 t = _mm_cvtpd_ps(_mm_sub_pd(u, _mm_cvtepi32_pd(k)));
      const int k0 = _mm_cvtsi128_si32(k), k1 = _mm_cvtsi128_si32(_mm_srli_si128(k, 4));
      const __m128 a = _mm_setr_ps(v[k0], v[k1], 0.0f, 0.0f);
      const __m128 b = _mm_setr_ps(v[k0 + 1], v[k1 + 1], 0.0f, 0.0f);
      const __m128 r = _mm_add_ps(a, _mm_mul_ps(t, _mm_sub_ps(b, a)));
      _mm_storel_pi(reinterpret_cast<__m64*>(out + i), r);
    }
#endif
    for (; i < n; ++i) out[i] = (*this)(static_cast<float>(sd[i]) * inv);
  }

  /// The value at and below the table's start (the lookup clamps there).
  float first() const { return v_.front(); }
  double x0() const { return x0_; }

  /// Bitwise equal to `t` at every sample, between samples and beyond both ends.
  bool sameAs(const DensityTable& t) const {
    const double dx = (t.x1() - t.x0()) / (t.size() - 1);
    for (int i = -2; i <= t.size() + 1; ++i) {
      for (double f : {0.0, 0.25, 0.5, 0.999}) {
        const double x = t.x0() + dx * (i + f);
        const float a = (*this)(x), b = t(x);
        if (std::memcmp(&a, &b, sizeof a) != 0) return false;
      }
    }
    return true;
  }

 private:
  double x0_, invDx_, last_;
  std::vector<float> v_;
};

// The tables a leaf reads, shared by every leaf with the same ones: a scene
// of 10^5 spheres of a few radii has a few sets, not 10^5 copies (each table
// and its Lookup is 16 KB, and checking a Lookup takes ~0.1 ms).
struct TableSet {
  std::vector<DensityTable> entityTables;  // paper model, normalized
  std::vector<Lookup> lookups;             // branch-free copies (entityTables or half-space)
  bool lookupsSame = true;                 // every Lookup equals its table (Lookup::sameAs)
};

// The shared set for one Eq1Tables and one key, built by `make` the first
// time (weak pointers: a set lives as long as a leaf uses it; the tables'
// owner is checked too, so a freed Eq1Tables at a reused address is no match).
std::shared_ptr<const TableSet> sharedTableSet(const std::shared_ptr<Eq1Tables>& tables,
                                               const std::string& key,
                                               const std::function<TableSet()>& make);

}  // namespace vs
