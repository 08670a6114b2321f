// The accuracy study of Sec. 4 (Figs. 9 and 10): a volume sampled sphere is
// ray traced one ray per pixel with the discrete tracer (Fig. 4, normals by
// the chosen estimator) and every ray is compared with the analytic sphere.
//
//   intersection error  |t_discrete - t_exact| along the ray, in voxels;
//   surface error       distance of the discrete hit from the true sphere,
//                       | |p - c| - r |, in voxels (the along-ray error without
//                       the rim's 1/cos magnification);
//   normal error        angle between the estimated normal at the discrete
//                       hit and the sphere's true normal there (radial), in
//                       degrees;
//   false hits / misses rays the discrete tracer hits but the sphere does not,
//                       and the reverse (all within a pixel of the silhouette).
// The cube study (cubeAccuracy) does the same on a box of side `cubeSide`,
// rotated about an oblique axis, centre off the lattice: every hit's distance
// to the true cube (|signed distance| of the hit point: the exact box distance),
// the hits near an edge (within 2 voxels of one on the true surface), the
// false hits' distance from the cube and the false misses' depth inside it
// (the deepest point of the ray's chord through the true cube); normals on the
// faces away from the edges. The cylinder study (cylinderAccuracy) does the
// same on a capped cylinder, whose rims are curved creases.
// Statistics are given over all rays that hit both, split into the core and
// the rim (rays whose closest approach to the centre is within 2 voxels of the
// radius), where the paper notes the error grows: a grazing ray meets the
// threshold surface at a shallow angle, so a small offset normal to the
// surface is a long one along the ray.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "volsample/core/volume.h"
#include "volsample/filters/filter.h"
#include "volsample/io/png.h"
#include "volsample/models/density_model.h"
#include "volsample/render/render.h"
#include "volsample/render/sampler.h"

namespace vs {

struct AccuracyOptions {
  int dims = 64;                     // cubic grid, spacing 1
  double radius = 24.0;              // voxels
  Vec3 center{31.73, 32.41, 31.88};  // off the voxel lattice, no symmetry
  Model model = Model::Distance;
  FilterSpec filter;
  DType dtype = DType::UInt8;
  GradientMethod normals = GradientMethod::Central;  // for Reconstruction::Trilinear
  Reconstruction reconstruction = Reconstruction::Trilinear;
  bool cubicHits = false;  // refine hits on the tricubic interpolant
  double step = 0.5;       // voxels
  int bisectionLevels = 8;
  int brickSize = 4;                  // the skip grid's (render key brick_size)
  int width = 256;                    // image side, pixels (orthographic, 2.2 radii wide)
  Vec3 viewDir{-0.48, -0.73, -0.49};  // oblique, so no axis is special
  // The cube study: side (voxels), rotation about an oblique axis; its centre is `center`.
  double cubeSide = 40.0;
  Vec3 cubeAxis{0.31, 0.52, 0.79};
  double cubeAngleDeg = 37.0;
  // The cylinder study: a capped cylinder (two circular rims, curved convex
  // creases) of this radius and height about `center`, its axis the cube's
  // rotation applied to z.
  double cylinderRadius = 20.0;
  double cylinderHeight = 30.0;
};

struct ErrorStats {
  std::uint64_t count = 0;
  double mean = 0.0, rms = 0.0, max = 0.0, p99 = 0.0;
  std::vector<float> values;  // every sample, for p99 (cleared by finish)
};

struct AccuracyReport {
  ErrorStats intersection, normal;          // all rays that hit both
  ErrorStats surface;                       // | |hit - centre| - radius |, voxels
  ErrorStats coreIntersection, coreNormal;  // closest approach below radius - 2 voxels
  ErrorStats rimIntersection, rimNormal;    // the rim band
  std::uint64_t rays = 0, falseHits = 0, falseMisses = 0;
  // The cube study: hits within 2 voxels of an edge (their surface error), the
  // false hits' distance from the cube and the false misses' depth in it.
  ErrorStats edgeSurface, falseHitDistance, falseMissDepth;
  int width = 0;
  /// Per pixel (row 0 at the top): errors, NaN where either missed; and the
  /// classification 0 = both miss, 1 = both hit, 2 = false hit, 3 = false miss.
  std::vector<float> intersectionError, normalError, surfaceError;
  std::vector<std::uint8_t> kind;
};

AccuracyReport sphereAccuracy(const AccuracyOptions& options);
AccuracyReport cubeAccuracy(const AccuracyOptions& options);
/// The cube study's statistics on the capped cylinder: hits near a rim are
/// those within 2 voxels of a cap plane and of the side.
AccuracyReport cylinderAccuracy(const AccuracyOptions& options);
/// The cube study's statistics on the cube minus the octant facing the
/// camera (a CSG difference): its three concave edges and concave corner
/// beside the convex ones. Hits near an edge are those within 2 voxels of two
/// face planes; a false miss's depth is the deepest point of its first chord
/// found by a ternary search (a lower bound where the chord is not convex).
AccuracyReport notchAccuracy(const AccuracyOptions& options);

/// Silhouette error of one single-ray antialiasing mode against the
/// supersampled analytic reference, over the edge pixels (those whose 3x3
/// neighbourhood in the reference spans more than 0.05 in grey value):
/// RMSE, mean error (bias: > 0 means silhouettes drawn too large) and maximum.
struct EdgeStats {
  std::string mode;
  std::uint64_t pixels = 0;
  double rmse = 0.0, bias = 0.0, maxAbs = 0.0;
};

/// Renders `inputs` with flat shading (silhouettes alone) by the discrete
/// tracer with antialias off, closeness and coverage, and by the analytic
/// tracer at 1 spp, and compares each with the analytic tracer at `refSpp`.
/// inputs.volume must be set (the discrete tracer's volume).
std::vector<EdgeStats> antialiasStudy(RenderInputs inputs, int refSpp);

/// The built-in scenes of the antialiasing study, flat white on black,
/// orthographic: a sphere, a tilted box and a thin disk; or one sphere alone.
const char* antialiasStudyScene(bool sphereOnly = false);

/// The paper's colour bins: green below b[0], yellow below b[1], red below
/// b[2], magenta above; black where both miss, blue a false hit, white a false
/// miss. Fig. 9: bins {0.05, 0.1, 0.2} voxels; Fig. 10: {0.5, 1.0, 1.5} degrees.
Image errorImage(const AccuracyReport& report, const std::vector<float>& errors,
                 const double bins[3]);

}  // namespace vs
