// Mesh files through vs::loadMesh: OFF (read by hand) and the assimp formats.
// The extension comes from the content, as a user's file would have it, so the
// corpus holds plain mesh files: "OFF" -> .off, "ply" -> .ply, "glTF" (binary)
// -> .glb, "{" -> .gltf, "solid" or an 84+ byte binary -> .stl, else .obj.
// Then a MeshShape is built from it (orientation analysis; the BVH and the
// feature tables on its first query, which follows), as a
// scene's mesh object does.
#include <cstring>

#include "fuzz_support.h"
#include "volsample/mesh/mesh.h"
#include "volsample/mesh/mesh_shape.h"

namespace {

const char* extensionFor(const std::uint8_t* data, std::size_t size) {
  const auto starts = [&](const char* s) {
    return size >= std::strlen(s) && std::memcmp(data, s, std::strlen(s)) == 0;
  };
  std::size_t i = 0;
  while (i < size && (data[i] == ' ' || data[i] == '\n' || data[i] == '\r' || data[i] == '\t')) ++i;
  if (starts("OFF")) return ".off";
  if (starts("ply")) return ".ply";
  if (starts("glTF")) return ".glb";
  if (i < size && data[i] == '{') return ".gltf";
  if (starts("solid")) return ".stl";
  if (size >= 84 && std::memchr(data, 0, size)) return ".stl";
  return ".obj";
}

}  // namespace

// Known third-party finding (docs/RELIABILITY.md): Debian's assimp 5.2 leaks
// about 2.4 KB when its ASCII STL reader meets a malformed number (its
// exception unwinds past new'd face arrays). Nothing of ours can free them;
// leaks with any volsample frame are still reported.
extern "C" const char* __lsan_default_suppressions() { return "leak:libassimp.so\n"; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      vs::fuzz::writeInput(std::string("in") + extensionFor(data, size), data, size);
  vs::fuzz::expectResultOrError([&] {
    vs::TriangleMesh mesh = vs::loadMesh(path);
    vs::MeshShape shape(std::move(mesh), vs::MeshSolid::Auto, 1.0);
    (void)shape.signedDistance(shape.bounds().lo);
  });
  return 0;
}
