// The cubic kernels' weights and their derivatives at the fractional offset t
// in [0, 1) of a sample between voxels 1 and 2 of the four 0..3: the volume
// sampler's tricubic gradients (sampler.cpp) and the traced reconstructions
// (reconstruction.cpp) evaluate the same two kernels.
#pragma once

namespace vs {

/// The uniform cubic B-spline (smoothing; interpolating after a prefilter).
inline void bsplineWeights(double t, double w[4], double dw[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = (1 - t) * (1 - t) * (1 - t) / 6.0;
  w[1] = (3 * t3 - 6 * t2 + 4) / 6.0;
  w[2] = (-3 * t3 + 3 * t2 + 3 * t + 1) / 6.0;
  w[3] = t3 / 6.0;
  dw[0] = -(1 - t) * (1 - t) / 2.0;
  dw[1] = (9 * t2 - 12 * t) / 6.0;
  dw[2] = (-9 * t2 + 6 * t + 3) / 6.0;
  dw[3] = t2 / 2.0;
}

/// Catmull-Rom (interpolating, local: reads only voxels within 2).
inline void catmullRomWeights(double t, double w[4], double dw[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t3 + 2 * t2 - t);
  w[1] = 0.5 * (3 * t3 - 5 * t2 + 2);
  w[2] = 0.5 * (-3 * t3 + 4 * t2 + t);
  w[3] = 0.5 * (t3 - t2);
  dw[0] = 0.5 * (-3 * t2 + 4 * t - 1);
  dw[1] = 0.5 * (9 * t2 - 10 * t);
  dw[2] = 0.5 * (-9 * t2 + 8 * t + 1);
  dw[3] = 0.5 * (3 * t2 - 2 * t);
}

}  // namespace vs
