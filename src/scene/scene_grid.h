// The scene file's "grid" block (docs/SCENE.md): dims, origin, spacing and
// directions, checked against the resource limits (docs/RELIABILITY.md).
// Errors name the key, e.g. "grid.dims[1]: must be positive (got 0)".
#pragma once

#include "volsample/core/grid.h"
#include "volsample/core/json_at.h"

namespace vs {

/// A plain grid ({"dims", "origin", "spacing", "directions"}).
Grid parseGrid(const JsonAt& n);

/// "spacing": one positive number or three.
Vec3 parseSpacing(const JsonAt& s);

}  // namespace vs
