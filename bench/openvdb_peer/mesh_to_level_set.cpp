// The benchmark peer of `volsample voxelize MESH --res N` (bench/mesh_vs_openvdb.sh):
// OpenVDB's mesh-to-level-set (narrow band of half width 3 voxels) on the same
// mesh and voxel size. The mesh is read with volsample's loader (so both sides
// read the file the same way); the time is that of meshToLevelSet alone, the
// mesh already in memory (the terms), and the load time is printed
// beside it.
//
//   volsample_openvdb_peer MESH N THREADS
//     prints "seconds active_voxels voxel_size load_seconds"
#include <oneapi/tbb/global_control.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "volsample/mesh/mesh.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MESH RES THREADS\n", argv[0]);
    return 2;
  }
  const int res = std::atoi(argv[2]), threads = std::atoi(argv[3]);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  openvdb::initialize();
  const auto t0 = std::chrono::steady_clock::now();
  const vs::TriangleMesh mesh = vs::loadMesh(argv[1]);
  const auto tLoaded = std::chrono::steady_clock::now();
  const vs::Aabb b = mesh.bounds();
  const vs::Vec3 ext = b.hi - b.lo;
  const double h = std::max(ext.x, std::max(ext.y, ext.z)) / res;  // as volsample's --res
  std::vector<openvdb::Vec3s> points;
  points.reserve(mesh.vertices.size());
  for (const vs::Vec3& v : mesh.vertices)
    points.emplace_back(float(v.x / h), float(v.y / h), float(v.z / h));  // index space
  std::vector<openvdb::Vec3I> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) tris.emplace_back(t[0], t[1], t[2]);
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(h);
  // Points in index space, as meshToLevelSet expects with a linear transform
  // (it converts world points through the transform otherwise).
  std::vector<openvdb::Vec3s> world;
  world.reserve(points.size());
  for (const auto& p : points) world.emplace_back(p * float(h));
  openvdb::FloatGrid::Ptr grid =
      openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, world, tris, 3.0f);
  const auto t1 = std::chrono::steady_clock::now();
  std::printf("%.4f %llu %.9g %.4f\n", std::chrono::duration<double>(t1 - tLoaded).count(),
              static_cast<unsigned long long>(grid->activeVoxelCount()), h,
              std::chrono::duration<double>(tLoaded - t0).count());
  return 0;
}
