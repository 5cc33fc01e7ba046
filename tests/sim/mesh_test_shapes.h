// Small closed meshes made of unit voxels, written as binary STL, ASCII STL or OBJ, for the mesh
// and MJCF tests. Their exact volume, centroid and inertia follow from the voxels.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::test {

using Voxel = std::tuple<int, int, int>;
using Triangle = std::array<Eigen::Vector3f, 3>;

// The outer surface of a union of voxels (cell size `cell`, shifted by `offset`), outward normals.
inline std::vector<Triangle> VoxelSurface(const std::vector<Voxel>& voxels, const sim::Vec3& cell,
                                          const sim::Vec3& offset) {
  const std::set<Voxel> filled(voxels.begin(), voxels.end());
  std::vector<Triangle> out;
  for (const auto& [i, j, k] : voxels) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int sign : {1, -1}) {
        int n[3] = {i, j, k};
        n[axis] += sign;
        if (filled.count({n[0], n[1], n[2]})) continue;
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        int base[3] = {i, j, k};
        if (sign > 0) base[axis] += 1;
        auto corner = [&](int a, int b) {
          double p[3] = {double(base[0]), double(base[1]), double(base[2])};
          p[u] += a;
          p[v] += b;
          return Eigen::Vector3f(float(p[0] * cell[0] + offset[0]), float(p[1] * cell[1] + offset[1]),
                                 float(p[2] * cell[2] + offset[2]));
        };
        Eigen::Vector3f q[4] = {corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)};
        if (sign < 0) std::swap(q[1], q[3]);
        out.push_back({q[0], q[1], q[2]});
        out.push_back({q[0], q[2], q[3]});
      }
    }
  }
  return out;
}

inline void WriteBinaryStl(const std::string& path, const std::vector<Triangle>& tris) {
  std::ofstream f(path, std::ios::binary);
  char header[80] = "solid binary file whose header starts like ASCII";
  f.write(header, 80);
  const uint32_t n = static_cast<uint32_t>(tris.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (const Triangle& t : tris) {
    const float normal[3] = {0, 0, 0};
    f.write(reinterpret_cast<const char*>(normal), 12);
    for (const Eigen::Vector3f& p : t) f.write(reinterpret_cast<const char*>(p.data()), 12);
    const uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

inline void WriteAsciiStl(const std::string& path, const std::vector<Triangle>& tris) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "solid shape\n");
  for (const Triangle& t : tris) {
    std::fprintf(f, " facet normal 0 0 0\n  outer loop\n");
    for (const Eigen::Vector3f& p : t) std::fprintf(f, "   vertex %.9g %.9g %.9g\n", p[0], p[1], p[2]);
    std::fprintf(f, "  endloop\n endfacet\n");
  }
  std::fprintf(f, "endsolid shape\n");
  std::fclose(f);
}

// OBJ with shared vertices and quads split into triangles by the writer's caller (triangles only).
inline void WriteObj(const std::string& path, const std::vector<Triangle>& tris) {
  std::vector<Eigen::Vector3f> vertices;
  auto index_of = [&](const Eigen::Vector3f& p) {
    for (size_t i = 0; i < vertices.size(); ++i)
      if (vertices[i] == p) return int(i) + 1;
    vertices.push_back(p);
    return int(vertices.size());
  };
  std::vector<std::array<int, 3>> faces;
  for (const Triangle& t : tris) faces.push_back({index_of(t[0]), index_of(t[1]), index_of(t[2])});
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "# voxel shape\no shape\n");
  for (const Eigen::Vector3f& p : vertices) std::fprintf(f, "v %.9g %.9g %.9g\n", p[0], p[1], p[2]);
  for (const auto& face : faces) std::fprintf(f, "f %d %d %d\n", face[0], face[1], face[2]);
  std::fclose(f);
}

// An L of four voxels (a corner and one arm along each axis): not convex.
inline std::vector<Voxel> LShape() { return {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}; }
// A 3x3x1 ring with the middle voxel missing: its centroid lies outside the solid.
inline std::vector<Voxel> Ring() {
  std::vector<Voxel> v;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != 1 || j != 1) v.push_back({i, j, 0});
  return v;
}

}  // namespace rfb::test
