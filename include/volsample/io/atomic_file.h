// Writing a file so that a failure never leaves a partial or damaged output.
//
// The data goes to a temporary file in the target's directory (same file
// system, so the final rename is atomic); commit() flushes, fsyncs and renames
// it onto the target. Until then an existing target is untouched, and the
// destructor removes the temporary when commit() was never reached (an
// exception unwound past the writer).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace vs {

class AtomicFile {
 public:
  /// Creates the temporary file; throws vs::Error naming `path` when the
  /// directory is missing or not writable.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& tempPath() const { return tempPath_; }

  /// The open temporary file, for C libraries that write to a FILE* (libpng).
  /// Write errors there are caught by commit() through ferror/fflush.
  std::FILE* file() { return file_; }

  /// Appends bytes; throws vs::Error (e.g. "out.nrrd: write failed: No space
  /// left on device").
  void write(const void* data, std::size_t size);

  /// Flushes, fsyncs, closes and renames onto path(). Throws on failure, in
  /// which case the temporary is removed and the target left as it was.
  void commit();

 private:
  void discard() noexcept;

  std::string path_;
  std::string tempPath_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

}  // namespace vs
