// PFM images (the spec's AOVs): "PF" (RGB) or "Pf" (grey) header, width and
// height, scale -1.0 (little-endian floats), rows from the bottom of the image
// to the top, as the format says.
#pragma once

#include <string>
#include <vector>

namespace vs {

struct PfmImage {
  int width = 0, height = 0, channels = 3;  // 3 ("PF") or 1 ("Pf")
  std::vector<float> pixels;                // rows top to bottom, channels interleaved
};

/// Writes atomically (io/atomic_file.h); the rows are flipped to bottom-to-top.
void writePfm(const PfmImage& image, const std::string& path);

/// Reads either endianness (the sign of the scale); rows come back top to bottom.
PfmImage readPfm(const std::string& path);

}  // namespace vs
