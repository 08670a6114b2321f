// Where voxel rows meet a sphere or a capsule grown by the filter's support:
// the voxelizer's band rows for round leaves (ObjectDensity::rowReach and the
// many-object pass's rowSpans). A row is the line (t, y, z), t along x. The
// many-object pass asks once per voxel row, several times per voxel of a thin
// strut, so the terms of a plane z are computed once (Plane) and the row
// itself is a few multiplies, one or two square roots and no call.
#pragma once

#include "volsample/shapes/round_solid.h"

namespace vs {

/// A round leaf's rows under a density model: the support (densities can be
/// non-zero) and the fill (every density is exactly 1). Bounds need not be
/// tight, only never short (the support) or never long (the fill): `pad`
/// covers the rounding of the geometry and of the voxels' positions.
struct RowSpans {
  RoundSolid solid;
  double support = 0.0;  // rho of the support: radius + the filter's support
  double fill = 0.0;     // rho of the fill; <= 0: none
  double pad = 0.0;

  /// One plane's rows.
  class Plane {
   public:
    Plane(const RowSpans& r, double z)
        : outer_(r.solid, r.support, r.pad, z),
          inner_(r.solid, r.fill > 0.0 ? r.fill : 0.0, -r.pad, z),
          hasFill_(r.fill > 0.0) {}
    bool rows(double& y0, double& y1) const { return outer_.rows(y0, y1); }
    /// false when the row has no non-zero density; else [x0, x1] the support
    /// and [f0, f1] the fill (f0 > f1: none).
    bool row(double y, double& x0, double& x1, double& f0, double& f1) const {
      if (!outer_.row(y, x0, x1)) return false;
      if (!hasFill_ || !inner_.row(y, f0, f1)) f0 = 1.0, f1 = 0.0;
      return true;
    }
    bool support(double y, double& x0, double& x1) const { return outer_.row(y, x0, x1); }

   private:
    RoundSolid::Plane outer_, inner_;
    bool hasFill_;
  };
};

}  // namespace vs
