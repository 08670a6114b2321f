// What the sampled-data test files share: scenes read in a temporary directory,
// one-line error checks and a hand-made int16 NIfTI-1 file.
#pragma once

#include <gtest/gtest.h>
#include <nifti/nifti1.h>
#include <zlib.h>

#include <string>
#include <vector>

#include "nifti_files.h"
#include "test_support.h"
#include "volsample/core/error.h"
#include "volsample/scene/scene.h"

namespace vs::test::sampled {

inline vs::Scene sceneIn(const TempDir& d, const std::string& json) {
  return vs::parseScene(json, "scene.json", d.path());
}

template <class F>
void expectError(F&& f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const vs::Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    for (const auto& n : needles)
      EXPECT_NE(msg.find(n), std::string::npos) << n << " not in: " << msg;
  }
}

// --- NIfTI files made by hand (tests/nifti_files.h) ----------------------------

// 5 x 4 x 3 int16 image, value 1 + i + 10 j + 100 k (all distinct, none zero).
inline constexpr int kNx = 5, kNy = 4, kNz = 3;
inline int value(int i, int j, int k) { return 1 + i + 10 * j + 100 * k; }

inline nifti_1_header header() { return vs::test::int16Header1(kNx, kNy, kNz); }

inline std::string int16Data() { return vs::test::int16Samples(kNx, kNy, kNz, value); }

}  // namespace vs::test::sampled
