// MRC2014 maps (any byte order, mode, axis mapping, extended header) through vs::readVolume.
#include "fuzz_support.h"
#include "volsample/io/volume_formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vs::fuzz::writeInput("in.mrc", data, size);
  vs::fuzz::expectResultOrError([&] { (void)vs::readVolume(path); });
  return 0;
}
