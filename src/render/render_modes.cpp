// The render modes `volsample render` knows (render key "mode"). A new mode is
// one more entry: its name, the render keys only it accepts, whether it needs
// the voxelized volume, and its function (render.h: RenderFn).
#include "volsample/render/dvr.h"
#include "volsample/render/render.h"

namespace vs {

const std::vector<RenderMode>& renderModes() {
  static const std::vector<RenderMode> modes = {
      {"surface", {}, true, &renderSurface},
      // Direct volume rendering of scans with geometry (dvr.h); voxelizes itself.
      {"dvr", dvrKeys(), false, &renderDvr},
  };
  return modes;
}

}  // namespace vs
