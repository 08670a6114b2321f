// NIfTI-1 files made by hand for the tests (io_nifti_test, sampled tests): a
// header for an nx x ny x nz int16 image with pixdim (2, 3, 4), its raw
// samples, and the file written from them (.nii, or gzip for .gz).
#pragma once

#include <gtest/gtest.h>
#include <nifti/nifti1.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "test_support.h"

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

/// Header, an empty extension block and `data`, gzip-compressed when the
/// path ends in ".gz" (any header struct: NIfTI-1 or NIfTI-2).
template <class Header>
void writeNifti(const std::string& path, const Header& h, const std::string& data) {
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes += std::string(4, '\0');  // no extensions
  bytes += data;
  if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
    gzFile f = gzopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(gzwrite(f, bytes.data(), unsigned(bytes.size())), int(bytes.size()));
    gzclose(f);
  } else {
    writeFile(path, bytes);
  }
}

}  // namespace vs::test
