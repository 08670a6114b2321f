// A consumer of the installed package: parses a one-sphere scene, voxelizes it
// and checks the result, through the public headers only.
#include <volsample/core/error.h>
#include <volsample/io/volume_formats.h>
#include <volsample/scene/scene.h>
#include <volsample/voxelize/voxelizer.h>

#include <cstdio>

int main() {
  try {
    const vs::Scene scene = vs::parseScene(R"({
      "grid": {"dims": [24, 24, 24], "origin": [0, 0, 0], "spacing": 1.0},
      "objects": [{"type": "sphere", "center": [11.5, 11.5, 11.5], "radius": 7}]})",
                                           "consumer");
    vs::VoxelizeOptions options;
    options.model = scene.model;
    options.dtype = scene.dtype;
    options.filter = scene.filter;
    const vs::VoxelizeResult r = vs::voxelize(scene.grid, scene.objects, options);
    const double centre = r.volume.density(11, 11, 11), corner = r.volume.density(0, 0, 0);
    const double surface = r.volume.density(11, 11, 4);  // 0.5 voxel inside the surface
    std::printf("centre %.3f, surface %.3f, corner %.3f\n", centre, surface, corner);
    if (centre != 1.0 || corner != 0.0 || !(surface > 0.3 && surface < 0.9)) {
      std::fprintf(stderr, "consumer: unexpected densities\n");
      return 1;
    }
    // .vdb through the OpenVDB module installed beside the library (found
    // through the RUNPATH the package gives this program).
    vs::writeVolume(r.volume, "consumer.vdb");
    if (vs::readVolume("consumer.vdb").density(11, 11, 4) != surface) {
      std::fprintf(stderr, "consumer: the .vdb did not read back\n");
      return 1;
    }
    // Errors are vs::Error with the one-line message.
    try {
      vs::parseScene(R"({"grid": {"dims": [4, 4, 4]}, "objects": [{"type": "cube"}]})", "bad");
      std::fprintf(stderr, "consumer: a bad scene was accepted\n");
      return 1;
    } catch (const vs::Error& e) {
      std::printf("error as expected: %s\n", e.what());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
