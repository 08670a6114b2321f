// A structural check of a .vdb file before OpenVDB reads it (docs/RELIABILITY.md, findings V1-V3).
// Internal to src/io/: readVdb (vdb.cpp) is its only user.
#pragma once

#include <cstddef>
#include <string>

namespace vs {

// What readVdb should ask OpenVDB for, once the file has passed the check.
struct VdbPrecheck {
  std::string gridName;     // the unique name of the FloatGrid to read ("density", else the first)
  std::size_t gridIndex{};  // its place among the file's grids
  bool hasGridOffsets{};    // io::File can seek to that grid (false: written by io::Stream)
  std::string listing;      // "name (type), ..." of every grid, for messages
  bool foundFloatGrid{};    // false: the file holds no FloatGrid (gridName is empty)
};

// Walks the file the way OpenVDB 10's reader will: the header, the grid descriptors, and the
// chosen FloatGrid (its metadata, transform, topology and leaf buffers; with no grid offsets,
// every grid, since io::Stream reads them all). Every length is checked against the bytes that
// remain, every compressed chunk's header against the chunk and the size the reader expects.
// Nothing is decompressed and nothing is allocated from a size in the file. Throws vs::Error
// naming the problem and its byte offset.
VdbPrecheck precheckVdbFile(const std::string& path);

}  // namespace vs
