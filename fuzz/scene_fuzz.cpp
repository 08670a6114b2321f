// Scene JSON: vs::parseScene with every object type, CSG and the render
// blocks, then vs::renderInputsFromScene and a few Shape queries on each
// object. Files a scene may name are in the work directory: mesh.off (a
// tetrahedron), vol.nrrd (a 4x4x4 volume) and mol.xyz (a water molecule).
#include <fstream>
#include <string>

#include "fuzz_support.h"
#include "volsample/io/nrrd.h"
#include "volsample/render/render.h"
#include "volsample/scene/scene.h"

namespace {

const std::filesystem::path& sceneDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = vs::fuzz::workDir();
    std::ofstream(d / "mesh.off") << "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                                     "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    std::ofstream(d / "mol.xyz") << "3\nwater\nO 0 0 0\nH 0.96 0 0\nH -0.24 0.93 0\n";
    vs::Grid g;
    g.dims = {4, 4, 4};
    vs::Volume v(g, vs::DType::UInt8);
    for (std::size_t i = 0; i < v.byteSize(); ++i) v.data()[i] = std::uint8_t(i * 37);
    vs::writeNrrd(v, (d / "vol.nrrd").string(), vs::NrrdEncoding::Raw);
    return d;
  }();
  return dir;
}

void touch(const vs::Object& o) {
  const vs::Aabb b = o.shape->bounds();
  (void)o.shape->signedDistance(0.5 * (b.lo + b.hi));
  (void)o.shape->signedDistance(b.lo);
  for (const vs::Object& c : o.children()) touch(c);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& dir = sceneDir();
  const std::string text(reinterpret_cast<const char*>(data), size);
  vs::fuzz::expectResultOrError([&] {
    const vs::Scene scene = vs::parseScene(text, "fuzz.json", dir);
    for (const vs::Object& o : scene.objects) touch(o);
    (void)vs::renderInputsFromScene(scene, "fuzz.json");
  });
  return 0;
}
