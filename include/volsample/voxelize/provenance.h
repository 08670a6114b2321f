// Provenance: the `volsample_*` metadata every output carries (NRRD keys,
// NIfTI extension, VDB grid metadata, Zarr's "volsample" attribute), saying
// how its voxels were made, so that the renderer and Python can read the
// model, the filter and each object's surface threshold back from a file.
//
// Contract. toMetadata(p) writes exactly the fields p has set, under the key
// names below, as strings: the model and kernel by their registry names, the
// filter radius and sigma as "{:g}", the object count as an integer, each
// object's threshold as "{:.9g}" (enough digits to read the double back within
// rounding), the region as "i0 j0 k0 i1 j1 k1"; an object's name only when not
// empty. fromMetadata(md) reads them back (absent keys stay unset; other keys
// are ignored) and throws vs::Error for a malformed one, naming it. The
// voxelizer lists objects only for scenes of at most kMaxObjectKeys objects
// (a header does not list 10^6 atoms); readers then fall back to the scene.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volsample/core/grid.h"
#include "volsample/filters/filter.h"
#include "volsample/models/model.h"

namespace vs {

inline constexpr std::string_view kModelKey = "volsample_model";
inline constexpr std::string_view kFilterKey = "volsample_filter";
inline constexpr std::string_view kFilterRadiusKey = "volsample_filter_radius";
inline constexpr std::string_view kFilterSigmaKey = "volsample_filter_sigma";  // gaussian only
inline constexpr std::string_view kObjectCountKey = "volsample_objects";
inline constexpr std::string_view kRegionKey = "volsample_region";
/// Written by the formats that do not store them natively (VDB: io/vdb.h).
inline constexpr std::string_view kStoredDTypeKey = "volsample_dtype";
inline constexpr std::string_view kStoredDimsKey = "volsample_dims";
/// Written by `volsample molecule` (sampled/molecule.h): what the map holds.
inline constexpr std::string_view kMoleculeAtomsKey = "volsample_molecule_atoms";
inline constexpr std::string_view kMoleculeSigmaScaleKey = "volsample_molecule_sigma_scale";
inline constexpr std::string_view kMoleculeUnitsKey = "volsample_molecule_units";
/// "volsample_object<o>_type", "_name", "_threshold".
std::string objectTypeKey(std::size_t o);
std::string objectNameKey(std::size_t o);
std::string objectThresholdKey(std::size_t o);

/// The most objects whose per-object keys the voxelizer writes.
inline constexpr std::size_t kMaxObjectKeys = 1024;

struct ObjectProvenance {
  std::string type;
  std::string name;                 // empty: not written
  std::optional<double> threshold;  // the density of its surface (ObjectDensity::surfaceDensity)
  bool operator==(const ObjectProvenance&) const = default;
};

struct Provenance {
  std::optional<Model> model;
  std::optional<Kernel> kernel;
  std::optional<double> radius, sigma;     // voxel units
  std::optional<std::size_t> objectCount;  // objects in the scene
  std::vector<ObjectProvenance> objects;   // objects 0, 1, ... with keys
  std::optional<IndexBox> region;          // the block of the grid (--region)
};

std::map<std::string, std::string> toMetadata(const Provenance& p);
Provenance fromMetadata(const std::map<std::string, std::string>& metadata);

}  // namespace vs
