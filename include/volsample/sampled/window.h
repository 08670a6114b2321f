// Intensity windowing: raw scanner values -> densities in [0, 1].
//
// A scan's raw values (CT Hounsfield units, MRI intensities, a simulation's
// electron density) are mapped linearly so that `lo` becomes 0 and `hi` 1,
// clamped outside. With the window chosen so that the tissue boundary of
// interest maps to the voxelizer's surface level (0.5), sampled data and
// volume sampled primitives share one threshold (paper Sec. 3: "treated
// uniformly as one data representation").
#pragma once

#include <cstddef>
#include <string>
#include <utility>

namespace vs {

struct WindowSpec {
  enum class Kind {
    Auto,         // [0, 1] when every value already lies there, else the data's min..max
    Range,        // [a, b] given directly ("window": [lo, hi])
    LevelWidth,   // level a, width b: [a - b/2, a + b/2] (radiology's window/level)
    Percentiles,  // the a-th and b-th percentiles of the data (0..100)
  };
  Kind kind = Kind::Auto;
  double a = 0.0, b = 0.0;
  /// Percentiles only: ignore samples equal to 0 (the empty background of a
  /// scan, which would otherwise dominate the low percentiles).
  bool ignoreZero = false;
};

/// The [lo, hi] a window spec gives for these values (lo < hi). Percentiles
/// interpolate linearly between order statistics (numpy's default). Throws
/// vs::Error when the spec is invalid or the data are constant.
std::pair<double, double> resolveWindow(const WindowSpec& spec, const float* values,
                                        std::size_t count);

/// values[i] = clamp((values[i] - lo) / (hi - lo), 0, 1).
void applyWindow(double lo, double hi, float* values, std::size_t count);

/// "auto", "[lo, hi]", "level L width W", "percentiles P0..P1": for metadata and messages.
std::string describeWindow(const WindowSpec& spec);

}  // namespace vs
