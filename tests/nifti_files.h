// NIfTI-1 files made by hand for the tests (io_test, sampled_test): a header
// for an nx x ny x nz int16 image with pixdim (2, 3, 4) and its raw samples.
#pragma once

#include <nifti/nifti1.h>

#include <cstdint>
#include <cstring>
#include <string>

namespace vs::test {

inline nifti_1_header int16Header1(int nx, int ny, int nz) {
  nifti_1_header h;
  std::memset(&h, 0, sizeof h);
  h.sizeof_hdr = 348;
  std::memcpy(h.magic, "n+1", 4);
  h.dim[0] = 3;
  h.dim[1] = static_cast<short>(nx);
  h.dim[2] = static_cast<short>(ny);
  h.dim[3] = static_cast<short>(nz);
  for (int i = 4; i < 8; ++i) h.dim[i] = 1;
  h.datatype = DT_INT16;
  h.bitpix = 16;
  h.pixdim[0] = 1;
  h.pixdim[1] = 2;
  h.pixdim[2] = 3;
  h.pixdim[3] = 4;
  h.vox_offset = 352;
  return h;
}

/// The samples value(i, j, k) as int16, i fastest.
template <class F>
std::string int16Samples(int nx, int ny, int nz, F&& value) {
  std::string data;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::int16_t v = static_cast<std::int16_t>(value(i, j, k));
        data.append(reinterpret_cast<const char*>(&v), 2);
      }
  return data;
}

}  // namespace vs::test
