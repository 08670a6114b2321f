// Writing a file so that a failure, or a kill, never leaves a partial or
// damaged output, nor a stray temporary.
//
// 1. The data goes to an unnamed temporary file in the target's directory
//    (Linux O_TMPFILE: same file system, and no name exists until commit, so a
//    process killed with SIGKILL mid-write leaves nothing behind).
// 2. commit() flushes and fsyncs it, links it under a private name and renames
//    that onto the target (atomic), then fsyncs the directory.
// 3. Until then an existing target is untouched; the destructor drops the
//    temporary when commit() was never reached (an exception unwound past the
//    writer), and a failed commit removes what it made.
//
// Where the file system lacks O_TMPFILE (or /proc is not mounted) the
// temporary is named `<target>.tmp-<pid>-<n>` from the start. Such temporaries
// left by dead processes (the pid no longer runs, the file is untouched for
// kStaleSeconds) are removed by the next AtomicFile for the same target, as is
// the short-lived link of step 2 should a kill land between link and rename.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace vs {

class AtomicFile {
 public:
  /// A named temporary this old whose writer's pid is gone is debris.
  static constexpr int kStaleSeconds = 10;

  /// Creates the temporary file; throws vs::Error naming `path` when the
  /// directory is missing or not writable.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& path() const { return path_; }

  /// A path that opens the temporary file, for libraries that open files by
  /// name themselves (OpenVDB's io::File, ...): `/proc/self/fd/<fd>` for an
  /// unnamed temporary, else its name. Write through it, close what the
  /// library opened, then commit(). Never rename or remove it yourself.
  const std::string& tempPath() const { return tempPath_; }

  /// The temporary's file descriptor, for C APIs that take one.
  int fd() const { return file_ ? ::fileno(file_) : -1; }

  /// The open temporary file, for C libraries that write to a FILE* (libpng).
  /// Write errors there are caught by commit() through ferror/fflush.
  std::FILE* file() { return file_; }

  /// True when the temporary has no name (O_TMPFILE).
  bool unnamed() const { return unnamed_; }

  /// Appends bytes; throws vs::Error (e.g. "out.nrrd: write failed: No space
  /// left on device").
  void write(const void* data, std::size_t size);

  /// Flushes, fsyncs, closes and renames onto path(). Throws on failure, in
  /// which case the temporary is removed and the target left as it was.
  void commit();

  /// Removes `<path>.tmp-<pid>-<n>` files of dead processes (see above);
  /// returns how many. Called by the constructor; errors are ignored.
  static int removeStaleTemporaries(const std::string& path) noexcept;

 private:
  void discard() noexcept;

  std::string path_;
  std::string tempPath_;  // what opens the temporary (see tempPath())
  std::string linkPath_;  // the named link made by commit() (unnamed case)
  std::FILE* file_ = nullptr;
  bool unnamed_ = false;
  bool committed_ = false;
};

}  // namespace vs
