// The array files of many-object scenes (object_arrays.h): spheres from .pdb, .csv and .npy,
// capsules from .csv and .npy. The first byte picks the reader; the rest is the file.
#include "fuzz_support.h"
#include "volsample/scene/object_arrays.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kKinds[] = {"s.pdb", "s.csv", "s.npy", "c.csv", "c.npy", "s.xyz"};
  const std::string name = kKinds[data[0] % 6];
  const std::string path = vs::fuzz::writeInput(name, data + 1, size - 1);
  // A fixed radius for files without one, 0 (none) on odd first bytes: both paths are read.
  const double radius = (data[0] / 6) % 2 ? 0.0 : 1.5;
  vs::fuzz::expectResultOrError([&] {
    if (name[0] == 's')
      (void)vs::readSphereFile(path, radius);
    else
      (void)vs::readCapsuleFile(path, radius);
  });
  return 0;
}
