// What the test suites share: a temporary directory, whole-file reads and
// writes, and running the volsample binary the way a user does.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <zlib.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "volsample/core/error.h"
#include "volsample/core/volume.h"
#include "volsample/models/object.h"

namespace vs::test {

namespace fs = std::filesystem;

/// A top-level scene object of one shape (what the scene parser makes of a primitive).
inline Object leaf(const std::string& type, ShapePtr shape) {
  Object o;
  o.type = type;
  o.shape = std::move(shape);
  return o;
}

/// A fresh directory under the system's temporary directory, removed with
/// everything in it. Files go in work() (= path()); logs() is a sibling that
/// holds a CLI run's stdout and stderr, so work() shows only what a command
/// wrote.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "volsample-test-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    root_ = tmpl;
    work_ = root_ / "work";
    fs::create_directory(work_);
    fs::create_directory(logs());
  }
  ~TempDir() {
    std::error_code ec;
    // A test may have taken its own permissions away (unwritable folders).
    fs::permissions(work_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(root_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const { return work_; }
  const fs::path& work() const { return work_; }
  fs::path logs() const { return root_ / "logs"; }
  fs::path operator/(const std::string& name) const { return work_ / name; }
  std::string file(const std::string& name) const { return (work_ / name).string(); }
  /// The names directly in work().
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(work_)) names.push_back(e.path().filename());
    return names;
  }

 private:
  fs::path root_, work_;
};

/// Every sample type, for tests that cover them all.
inline constexpr DType kDTypes[] = {DType::UInt8, DType::UInt16, DType::Float32};

/// An axis-aligned grid with an odd size, spacing and origin on every axis,
/// so that a swapped axis or a lost digit of the origin shows.
inline Grid oddGrid(std::array<std::int64_t, 3> dims = {19, 14, 11}) {
  Grid g;
  g.dims = dims;
  g.origin = Vec3(-3.1, 0.7, 12.345678901);
  g.spacing = Vec3(0.1, 0.3, 1.7);
  return g;
}

inline std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void writeFile(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

/// `data` as one gzip member, made by zlib itself (independent of our writer).
inline std::string gzipBytes(const std::string& data, int level = 6, int memLevel = 8) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, level, Z_DEFLATED, 15 + 16, memLevel, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, uLong(data.size())) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = uInt(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = uInt(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

/// Expects fn to throw vs::Error, on one line, whose message contains every part.
inline void expectError(const std::function<void()>& fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "expected vs::Error containing '" << parts.front() << "'";
  } catch (const vs::Error& e) {
    const std::string msg = e.what();
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "multi-line message: " << msg;
  }
}

/// The stored bytes of voxels `block` (indices of `whole`'s grid) of `whole`, i fastest.
inline std::vector<std::uint8_t> blockBytes(const Volume& whole, const IndexBox& block) {
  const std::size_t es = dtypeSize(whole.dtype());
  std::vector<std::uint8_t> out;
  for (std::int64_t k = block.lo[2]; k < block.hi[2]; ++k)
    for (std::int64_t j = block.lo[1]; j < block.hi[1]; ++j) {
      const std::uint8_t* p = whole.data() + whole.grid().linear(block.lo[0], j, k) * es;
      out.insert(out.end(), p, p + std::size_t(block.size(0)) * es);
    }
  return out;
}

/// Expects a and b to have the same dtype, grid, bytes and metadata.
inline void expectSameVolume(const Volume& a, const Volume& b) {
  EXPECT_EQ(a.dtype(), b.dtype());
  EXPECT_EQ(a.grid().dims, b.grid().dims);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.grid().origin[k], b.grid().origin[k]);
    EXPECT_EQ(a.grid().spacing[k], b.grid().spacing[k]);
  }
  ASSERT_EQ(a.byteSize(), b.byteSize());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.byteSize()), 0);
  EXPECT_EQ(a.metadata(), b.metadata());
}

/// Every entry under dir (recursively, hidden ones too), relative to it.
inline std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    out.insert(fs::relative(e.path(), dir).string());
  return out;
}

#ifdef VOLSAMPLE_CLI
struct CliRun {
  int rc = -1;
  std::string out, err;
};

/// Runs `volsample ARGS` in d.work() with an empty stdin; stdout and stderr
/// are captured through d.logs(). `env` goes before the program (variable
/// assignments, or `env -u NAME`).
inline CliRun runCli(const TempDir& d, const std::string& args, const std::string& env = "") {
  const std::string cmd = "cd '" + d.work().string() + "' && " + env + " '" VOLSAMPLE_CLI "' " +
                          args + " >'" + (d.logs() / "out").string() + "' 2>'" +
                          (d.logs() / "err").string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readFile(d.logs() / "out");
  r.err = readFile(d.logs() / "err");
  return r;
}

/// `ldd volsample`'s output: the libraries the CLI loads at start ("" where
/// there is no ldd).
inline std::string cliLibraries() {
  FILE* p = ::popen("ldd '" VOLSAMPLE_CLI "' 2>/dev/null", "r");
  if (!p) return "";
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  return ::pclose(p) == 0 ? out : "";
}
#endif

}  // namespace vs::test
