// libvolsample_assimp.so: the mesh formats that assimp reads (assimp_module_api.h).
#include <assimp/scene.h>
#include <fmt/format.h>

#include <assimp/Importer.hpp>
#include <exception>

#include "../assimp_module_api.h"

namespace vs::assimp_module {

namespace {

struct BadFace {
  std::string message;
};

// Appends the meshes of `node` and its children, in world space of the file.
void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent,
             const std::string& name, std::vector<Vec3>& verts, std::vector<Tri>& tris) {
  const aiMatrix4x4 m = parent * node->mTransformation;
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[k]];
    const auto base = static_cast<std::uint32_t>(verts.size());
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D v = m * mesh->mVertices[i];
      verts.emplace_back(v.x, v.y, v.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices < 3) continue;  // points and lines have no surface
      for (unsigned j = 0; j < face.mNumIndices; ++j)
        if (face.mIndices[j] >= mesh->mNumVertices)
          throw BadFace{fmt::format("{}: face {} has vertex index {} (the mesh has {})", name, f,
                                    face.mIndices[j], mesh->mNumVertices)};
      for (unsigned j = 1; j + 1 < face.mNumIndices; ++j)
        tris.push_back(
            {base + face.mIndices[0], base + face.mIndices[j], base + face.mIndices[j + 1]});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(scene, node->mChildren[c], m, name, verts, tris);
}

std::string read(const std::string& path, const std::string& name, std::vector<Vec3>& verts,
                 std::vector<Tri>& tris) {
  try {
    Assimp::Importer importer;
    // No post-processing: triangulation and joining are done by the library
    // (assimp's joining compares normals and texture coordinates too, which
    // would keep STL's per-face corners apart).
    const aiScene* scene = importer.ReadFile(path, 0);
    if (!scene || !scene->mRootNode)
      return fmt::format("{}: cannot read mesh: {}", name, importer.GetErrorString());
    collect(scene, scene->mRootNode, aiMatrix4x4(), name, verts, tris);
    return {};
  } catch (const BadFace& e) {
    return e.message;
  } catch (const std::bad_alloc&) {
    return fmt::format("{}: out of memory reading the mesh", name);
  } catch (const std::exception& e) {
    return fmt::format("{}: cannot read mesh: {}", name, e.what());
  }
}

const Api kApi = {kAbiVersion, static_cast<std::uint32_t>(sizeof(Vec3)), &read};

}  // namespace

}  // namespace vs::assimp_module

extern "C" __attribute__((visibility("default"))) const vs::assimp_module::Api*
VOLSAMPLE_ASSIMP_ENTRY() {
  return &vs::assimp_module::kApi;
}
