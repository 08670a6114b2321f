// Which pass of the voxelizer writes each object (voxelizer.h, step 2).
//
// Contract. planPasses(writers, model, perObject) reads each writer's
// declared mode (object_writer.h) and returns:
//   - tiled: the objects whose writer is WriteMode::Tiled, in increasing
//     order, when the tiled pass writes the main output: always for the
//     distance, paper and point models without per-object outputs, and under
//     the exact model when two or more objects are on the generic writer
//     (Eq. 1 of their set union, which is not the maximum of their densities,
//     needs them in one pass); empty otherwise;
//   - inTiledPass[o]: object o is in `tiled`;
//   - exactUnion: the exact model with two or more generic-writer objects.
// Every other object is written by its own writer, one by one in object
// order; with per-object outputs (labels, fractions) every object is, into
// the scratch slab, and the tiled pass (under exactUnion) still writes the
// main output.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "volsample/models/model.h"
#include "volsample/voxelize/object_writer.h"

namespace vs {

struct PassPlan {
  std::vector<std::size_t> tiled;  // tiled index -> object index
  std::vector<char> inTiledPass;   // per object: written by the tiled pass
  bool exactUnion = false;
};

PassPlan planPasses(const std::vector<std::unique_ptr<ObjectWriter>>& writers, Model model,
                    bool perObject);

}  // namespace vs
