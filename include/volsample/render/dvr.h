// Direct volume rendering of sampled data with voxelized geometry (render
// mode "dvr"; paper Sec. 3: "the intermixed datasets are treated uniformly as
// one data representation and can be rendered using any volume rendering
// method"; Fig. 7: a simulated molecule reflected in volume sampled mirrors).
//
// The scene's objects fall in two groups, each voxelized onto the scene grid:
//   - scan objects (any object with a "volume" leaf, e.g. a head minus a
//     sphere, Fig. 8): float32, classified by a transfer function that gives
//     colour and opacity per density, and composited front to back
//     (Drebin et al. 1988; Levoy 1988) with opacity correction for the step,
//     gradient (Phong) shading, and early ray termination;
//   - geometry (every other object): opaque surfaces at their threshold,
//     found by the discrete ray tracer (discrete_tracer.h, Fig. 4) with its
//     near misses composited as partial layers (the paper's closeness ratio),
//     Phong-shaded with soft shadows, and mirrors: a reflective surface
//     continues the compositing along the reflected ray, so the scan shows in
//     the mirror.
// Empty-space skipping: the skip grid (skip_grid.h) over the scan, skipping
// bricks whose maximum lies where the transfer function is transparent; the
// tracer skips its own. Every pixel is independent: output is the same for
// any thread count.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "volsample/render/render.h"

namespace vs {

struct TransferPoint {
  double value = 0.0;    // density
  Vec3 color{1.0};       // linear RGB
  double opacity = 0.0;  // per voxel length (the smallest spacing), in [0, 1]
};

/// Piecewise linear in density between the points; constant beyond the ends.
class TransferFunction {
 public:
  /// Throws vs::Error unless there is at least one point, values strictly
  /// increase, colours and opacities lie in [0, 1].
  explicit TransferFunction(std::vector<TransferPoint> points);

  void evaluate(double density, Vec3& color, double& opacity) const;
  /// Opacity is exactly 0 for every density below this (-infinity when it
  /// is not 0 at density 0): bricks whose maximum is below it are skipped.
  double transparentBelow() const { return transparentBelow_; }
  const std::vector<TransferPoint>& points() const { return points_; }

 private:
  std::vector<TransferPoint> points_;
  double transparentBelow_;
};

struct DvrSettings {
  /// Default: transparent up to 0.3, then white rising to opacity 0.5 at 1.
  std::vector<TransferPoint> transfer{{0.3, Vec3(1.0), 0.0}, {1.0, Vec3(1.0), 0.5}};
  double opacityCutoff = 0.99;  // early ray termination: stop once this opaque
  bool volumeShading = true;    // Phong by the scan's gradient; false: emission only
};

/// The dvr keys of the "render" block (RenderSettings::modeKeys): errors name
/// the key path, e.g. "render.transfer_function[1].value: must increase".
DvrSettings parseDvrSettings(const nlohmann::json& modeKeys, const std::string& path = "render");

/// The render keys only "dvr" accepts.
const std::vector<std::string>& dvrKeys();

/// A scene made ready for direct volume rendering: the scan objects and the
/// geometry voxelized (separately, onto the scene grid), the skip grid and the
/// tracer built. The inputs are borrowed and must outlive it.
class DvrRenderer {
 public:
  /// Throws vs::Error for bad dvr keys or voxelization errors.
  explicit DvrRenderer(const RenderInputs& inputs);
  ~DvrRenderer();
  /// Renders the image (oneTBB over 16x16 tiles; same result for any thread count).
  RenderOutput render() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The "dvr" render mode (render.h: RenderFn): DvrRenderer(inputs).render().
/// Needs no prepared volume: it voxelizes the scan objects and the geometry itself.
RenderOutput renderDvr(const RenderInputs& inputs);

}  // namespace vs
