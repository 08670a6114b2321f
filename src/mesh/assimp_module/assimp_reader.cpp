// libvolsample_assimp.so: the mesh formats that assimp reads (assimp_module_api.h).
#include <assimp/scene.h>
#include <fmt/format.h>

#include <assimp/Importer.hpp>
#include <exception>
#include <new>

#include "../assimp_module_api.h"

namespace vs::assimp_module {

namespace {

// Appends the meshes of `node` and its children, in world space of the file;
// returns "" or the problem.
std::string collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent,
                    const std::string& path, std::vector<Vec3>& verts, std::vector<Tri>& tris) {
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
          return fmt::format("{}: face {} has vertex index {} (the mesh has {})", path, f,
                             face.mIndices[j], mesh->mNumVertices);
      for (unsigned j = 1; j + 1 < face.mNumIndices; ++j)
        tris.push_back(
            {base + face.mIndices[0], base + face.mIndices[j], base + face.mIndices[j + 1]});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    if (std::string problem = collect(scene, node->mChildren[c], m, path, verts, tris);
        !problem.empty())
      return problem;
  return {};
}

std::string read(const std::string& path, std::vector<Vec3>& verts, std::vector<Tri>& tris) {
  try {
    Assimp::Importer importer;
    // No post-processing: triangulation and joining are done by the library
    // (assimp's joining compares normals and texture coordinates too, which
    // would keep STL's per-face corners apart).
    const aiScene* scene = importer.ReadFile(path, 0);
    if (!scene || !scene->mRootNode)
      return fmt::format("{}: cannot read mesh: {}", path, importer.GetErrorString());
    return collect(scene, scene->mRootNode, aiMatrix4x4(), path, verts, tris);
  } catch (const std::bad_alloc&) {
    return fmt::format("{}: out of memory reading the mesh", path);
  } catch (const std::exception& e) {
    return fmt::format("{}: cannot read mesh: {}", path, e.what());
  }
}

const Api kApi = {kAbiVersion, static_cast<std::uint32_t>(sizeof(Vec3)), &read};

}  // namespace

}  // namespace vs::assimp_module

extern "C" __attribute__((visibility("default"))) const vs::assimp_module::Api*
VOLSAMPLE_ASSIMP_ENTRY() {
  return &vs::assimp_module::kApi;
}
