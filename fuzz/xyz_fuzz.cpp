// XYZ atom lists (vs::readXyz), the input of Figure 7's molecule volumes.
#include "fuzz_support.h"
#include "volsample/sampled/molecule.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vs::fuzz::writeInput("in.xyz", data, size);
  vs::fuzz::expectResultOrError([&] { (void)vs::readXyz(path); });
  return 0;
}
