#include "volsample/io/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "volsample/error.h"

namespace vs {

namespace {
std::atomic<unsigned> tempCounter{0};

std::string errnoText(int err) { return std::strerror(err); }
}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_.empty()) throw Error("cannot write a file with an empty name");
  // O_EXCL with a pid+counter name: never clobbers another writer's temporary.
  int fd = -1;
  int err = 0;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    tempPath_ = fmt::format("{}.tmp-{}-{}", path_, ::getpid(), tempCounter.fetch_add(1));
    fd = ::open(tempPath_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    err = errno;
    if (fd < 0 && err != EEXIST) break;
  }
  if (fd < 0) {
    tempPath_.clear();
    const std::filesystem::path dir = std::filesystem::path(path_).parent_path();
    throw Error(fmt::format("{}: cannot create file in '{}': {}", path_,
                            dir.empty() ? std::string(".") : dir.string(), errnoText(err)));
  }
  file_ = ::fdopen(fd, "wb");
  if (!file_) {
    err = errno;
    ::close(fd);
    ::unlink(tempPath_.c_str());
    tempPath_.clear();
    throw Error(fmt::format("{}: cannot open for writing: {}", path_, errnoText(err)));
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) discard();
}

void AtomicFile::discard() noexcept {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  if (!tempPath_.empty()) {
    ::unlink(tempPath_.c_str());
    tempPath_.clear();
  }
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (!file_) throw Error(fmt::format("{}: write after commit", path_));
  if (size == 0) return;
  if (std::fwrite(data, 1, size, file_) != size)
    throw Error(fmt::format("{}: write failed: {}", path_, errnoText(errno)));
}

void AtomicFile::commit() {
  if (committed_) return;
  if (!file_) throw Error(fmt::format("{}: commit of a discarded file", path_));
  // Check every step: a full disk often shows up only at flush or close.
  if (std::fflush(file_) != 0 || std::ferror(file_)) {
    const int err = errno;
    discard();
    throw Error(fmt::format("{}: write failed: {}", path_, errnoText(err)));
  }
  if (::fsync(::fileno(file_)) != 0 && errno != EINVAL) {
    const int err = errno;
    discard();
    throw Error(fmt::format("{}: fsync failed: {}", path_, errnoText(err)));
  }
  const int closeResult = std::fclose(file_);
  file_ = nullptr;
  if (closeResult != 0) {
    const int err = errno;
    discard();
    throw Error(fmt::format("{}: close failed: {}", path_, errnoText(err)));
  }
  if (std::rename(tempPath_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    discard();
    throw Error(fmt::format("{}: cannot replace file: {}", path_, errnoText(err)));
  }
  tempPath_.clear();
  committed_ = true;
  // Persist the rename itself; failure here does not undo a finished write.
  const std::filesystem::path dir = std::filesystem::path(path_).parent_path();
  const int dirFd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dirFd >= 0) {
    ::fsync(dirFd);
    ::close(dirFd);
  }
}

}  // namespace vs
