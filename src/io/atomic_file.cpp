#include "volsample/io/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "volsample/core/error.h"

namespace vs {

namespace {
std::atomic<unsigned> tempCounter{0};

std::string errnoText(int err) { return std::strerror(err); }

std::string directoryOf(const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  return dir.empty() ? std::string(".") : dir.string();
}

// linkat() of an O_TMPFILE file goes through /proc/self/fd (unprivileged).
bool procFdUsable() {
  static const bool usable = ::access("/proc/self/fd", X_OK) == 0;
  return usable;
}

// A fresh `<path>.tmp-<pid>-<n>` created with O_EXCL (never another writer's):
// returns the fd, or -1 with errno set.
int createNamed(const std::string& path, int flags, std::string& name) {
  int fd = -1;
  for (int attempt = 0; attempt < 100; ++attempt) {
    name = fmt::format("{}.tmp-{}-{}", path, ::getpid(), tempCounter.fetch_add(1));
    fd = ::open(name.c_str(), flags | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) break;
  }
  if (fd < 0) name.clear();
  return fd;
}
}  // namespace

int AtomicFile::removeStaleTemporaries(const std::string& path) noexcept {
  const std::string dir = directoryOf(path);
  const std::string prefix = std::filesystem::path(path).filename().string() + ".tmp-";
  DIR* d = ::opendir(dir.c_str());
  if (!d) return 0;
  int removed = 0;
  const std::time_t now = std::time(nullptr);
  while (const dirent* e = ::readdir(d)) {
    const std::string_view name(e->d_name);
    if (name.substr(0, prefix.size()) != prefix) continue;
    // "<pid>-<n>" after the prefix, nothing else.
    const std::string_view rest = name.substr(prefix.size());
    long pid = 0;
    unsigned long n = 0;
    const auto [p, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), pid);
    if (ec != std::errc() || pid <= 0 || p == rest.data() + rest.size() || *p != '-') continue;
    const auto [q, ec2] = std::from_chars(p + 1, rest.data() + rest.size(), n);
    if (ec2 != std::errc() || q != rest.data() + rest.size()) continue;
    // Dead writer (ESRCH) and untouched for a while: a writer in another pid
    // namespace keeps writing, so its file stays fresh.
    if (pid == ::getpid() || ::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
    const std::string full = dir + "/" + std::string(name);
    struct stat st {};
    if (::lstat(full.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    if (now - st.st_mtime < kStaleSeconds) continue;
    if (::unlink(full.c_str()) == 0) ++removed;
  }
  ::closedir(d);
  return removed;
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_.empty()) throw Error("cannot write a file with an empty name");
  const std::string dir = directoryOf(path_);
  removeStaleTemporaries(path_);
  int fd = -1;
  int err = 0;
#ifdef O_TMPFILE
  if (procFdUsable()) {
    fd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
    err = errno;
    if (fd >= 0) {
      unnamed_ = true;
      tempPath_ = fmt::format("/proc/self/fd/{}", fd);
    } else if (err != EOPNOTSUPP && err != EISDIR && err != EINVAL) {
      // A real failure (no such directory, no permission, read-only).
      throw Error(fmt::format("{}: cannot create file in '{}': {}", path_, dir, errnoText(err)));
    }
  }
#endif
  if (fd < 0) {
    fd = createNamed(path_, O_WRONLY, tempPath_);
    err = errno;
  }
  if (fd < 0)
    throw Error(fmt::format("{}: cannot create file in '{}': {}", path_, dir, errnoText(err)));
  file_ = ::fdopen(fd, "wb");
  if (!file_) {
    err = errno;
    ::close(fd);
    if (!unnamed_) ::unlink(tempPath_.c_str());
    tempPath_.clear();
    throw Error(fmt::format("{}: cannot open for writing: {}", path_, errnoText(err)));
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) discard();
}

void AtomicFile::discard() noexcept {
  if (file_) {
    std::fclose(file_);  // an unnamed temporary vanishes here
    file_ = nullptr;
  }
  if (!unnamed_ && !tempPath_.empty()) ::unlink(tempPath_.c_str());
  if (!linkPath_.empty()) ::unlink(linkPath_.c_str());
  tempPath_.clear();
  linkPath_.clear();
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
  auto failWith = [&](const char* what, int err) {
    discard();
    throw Error(fmt::format("{}: {}: {}", path_, what, errnoText(err)));
  };
  // Check every step: a full disk often shows up only at flush or close.
  if (std::fflush(file_) != 0 || std::ferror(file_)) failWith("write failed", errno);
  if (::fsync(::fileno(file_)) != 0 && errno != EINVAL) failWith("fsync failed", errno);
  std::string named = tempPath_;
  if (unnamed_) {
    // Give the finished data a private name in the same directory; the rename
    // below replaces the target atomically (linkat cannot overwrite).
    int err = 0;
    for (int attempt = 0; attempt < 100; ++attempt) {
      named = fmt::format("{}.tmp-{}-{}", path_, ::getpid(), tempCounter.fetch_add(1));
      if (::linkat(AT_FDCWD, tempPath_.c_str(), AT_FDCWD, named.c_str(), AT_SYMLINK_FOLLOW) == 0) {
        err = 0;
        break;
      }
      err = errno;
      if (err != EEXIST) break;
    }
    if (err != 0) failWith("cannot link the finished file into place", err);
    linkPath_ = named;
  }
  const int closeResult = std::fclose(file_);
  file_ = nullptr;
  if (closeResult != 0) failWith("close failed", errno);
  if (std::rename(named.c_str(), path_.c_str()) != 0) failWith("cannot replace file", errno);
  tempPath_.clear();
  linkPath_.clear();
  committed_ = true;
  // Persist the rename itself; failure here does not undo a finished write.
  const int dirFd = ::open(directoryOf(path_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dirFd >= 0) {
    ::fsync(dirFd);
    ::close(dirFd);
  }
}

}  // namespace vs
