// NIfTI-1 and NIfTI-2 input through vs::readVolume: .nii.gz when the input
// starts with the gzip magic, else .nii (the reader accepts either in both).
#include "fuzz_support.h"
#include "volsample/io/volume_formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  const std::string path = vs::fuzz::writeInput(gz ? "in.nii.gz" : "in.nii", data, size);
  vs::fuzz::expectResultOrError([&] { (void)vs::readVolume(path); });
  return 0;
}
