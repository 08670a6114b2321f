// The CSG combination of densities (a CSG node whose model combines its
// children's densities, or any tree with sampled data): out = a op b, voxel by
// voxel, with a = out and b = the next child's densities.
#pragma once

#include <algorithm>

#include "volsample/shapes/shape.h"

namespace vs {

[[gnu::always_inline]] inline void combineDensities(CsgOp op, bool product, float* out,
                                                    const float* tmp, int n) {
  if (product) {
    // The product algebra (docs/SAMPLED.md): a + b - ab, ab, a(1 - b);
    // the same as min/max where either operand is 0 or 1.
    switch (op) {
      case CsgOp::Union:
        for (int i = 0; i < n; ++i) out[i] = out[i] + tmp[i] - out[i] * tmp[i];
        break;
      case CsgOp::Intersection:
        for (int i = 0; i < n; ++i) out[i] = out[i] * tmp[i];
        break;
      case CsgOp::Difference:
        for (int i = 0; i < n; ++i) out[i] = out[i] * (1.0f - tmp[i]);
        break;
    }
    return;
  }
  // Fractional CSG on densities (matte volumes): max, min, min(a, 1 - b).
  switch (op) {
    case CsgOp::Union:
      for (int i = 0; i < n; ++i) out[i] = std::max(out[i], tmp[i]);
      break;
    case CsgOp::Intersection:
      for (int i = 0; i < n; ++i) out[i] = std::min(out[i], tmp[i]);
      break;
    case CsgOp::Difference:
      for (int i = 0; i < n; ++i) out[i] = std::min(out[i], 1.0f - tmp[i]);
      break;
  }
}

}  // namespace vs
