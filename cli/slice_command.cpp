// volsample slice VOLUME... -o SLICE.png [--axis z] [--index K]: one slice of
// each volume as a PNG, side by side (io/slice.h).
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "choices.h"
#include "commands.h"
#include "volsample/io/png.h"
#include "volsample/io/slice.h"
#include "volsample/io/volume_formats.h"
#include "volsample/voxelize/provenance.h"

namespace vs_cli {

namespace {

// The slice's image, reading only the slice's plane where the format can
// (a Zarr array's chunks that meet it). The whole volume is read instead
// when the default window needs every value: a float32 volume that is not
// volsample's own densities, whose window is its min..max.
vs::Image sliceOf(const std::string& path, vs::SliceOptions so) {
  const vs::VolumeFormat* format = vs::findVolumeFormat(path);
  const bool window = !std::isnan(so.windowLow) && !std::isnan(so.windowHigh);
  if (format && format->readRegion && format->grid) {
    // The header's grid as it is (readVolumeGrid would refuse a 2D image,
    // which slices fine).
    const vs::Grid grid = format->grid(path).grid;
    const std::int64_t n = so.axis >= 0 && so.axis < 3 ? grid.dims[std::size_t(so.axis)] : 0;
    const std::int64_t index = so.index == -1 ? n / 2 : so.index;
    if (index >= 0 && index < n) {
      vs::IndexBox plane = grid.box();
      plane.lo[std::size_t(so.axis)] = index;
      plane.hi[std::size_t(so.axis)] = index + 1;
      const vs::Volume v = vs::readVolumeRegion(path, plane);
      const bool densities =
          v.dtype() != vs::DType::Float32 || v.metadata().count(std::string(vs::kModelKey)) > 0;
      if (window || densities) {
        so.index = 0;
        return vs::sliceImage(v, so);
      }
    }
  }
  return vs::sliceImage(vs::readVolume(path), so);
}

}  // namespace

Subcommand addSliceCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> paths;
    std::string output, axis = "z";
    vs::SliceOptions options;
    std::vector<double> window;
  };
  auto a = std::make_shared<Args>();
  auto* slice = app.add_subcommand(
      "slice", "Write one slice of a volume as a PNG (several volumes: side by side)");
  slice
      ->add_option("volumes", a->paths,
                   "Volume file(s) (" + extensionList(VolumeFiles::Readable) + ")")
      ->required();
  slice->add_option("-o,--output", a->output, "Output image (.png)")->required();
  slice->add_option("--axis", a->axis, "Slice axis: x, y or z. Default: z")
      ->check(CLI::IsMember({"x", "y", "z"}));
  slice->add_option("--index", a->options.index, "Slice index along the axis. Default: the middle");
  slice->add_option("--scale", a->options.scale, "Nearest-neighbour magnification. Default: 1")
      ->check(CLI::PositiveNumber);
  slice
      ->add_option("--window", a->window,
                   "Value range mapped to black..white (two numbers). Default: [0, 1] for "
                   "densities, else the data's range")
      ->expected(2);
  slice->add_flag("--colormap", a->options.colormap,
                  "Colour-map the values (viridis) instead of grey");
  return {slice, [a] {
            vs::SliceOptions so = a->options;
            so.axis = a->axis == "x" ? 0 : a->axis == "y" ? 1 : 2;
            if (a->window.size() == 2) {
              so.windowLow = a->window[0];
              so.windowHigh = a->window[1];
            }
            std::vector<vs::Image> images;
            for (const std::string& path : a->paths) images.push_back(sliceOf(path, so));
            vs::writePng(images.size() == 1 ? images.front() : vs::sideBySide(images, 4 * so.scale),
                         a->output);
            return 0;
          }};
}

}  // namespace vs_cli
