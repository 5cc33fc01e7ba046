// Triangle meshes for mesh assets: reading STL (binary and ASCII) and Wavefront OBJ through
// assimp, and the mass properties MuJoCo's model compiler derives from a mesh.
//
// MuJoCo 2.2.2 semantics (checked against libmujoco 2.2.2, see tests/sim/mesh_inertia_test.cpp):
//   - vertices are float; the mesh is transformed by refpos/refquat, then scaled per axis (a
//     mirroring scale, product < 0, flips the triangle winding);
//   - the mesh is then re-centred on its centroid and rotated onto its principal axes of inertia;
//     the geoms that use it are moved by that frame (geom pose = user pose * mesh frame);
//   - default ("legacy") mass properties: volume and centroid come from pyramids between the
//     area-weighted face centroid and each face with |volume| (exact for convex meshes, not for
//     others), the inertia from pyramids between the centroid and each face, again with |volume|;
//     the geom then gets the mass and inertia of the box with the same principal moments per unit
//     mass (the "equivalent inertia box"), so mass = density * box volume, not mesh volume;
//   - compiler exactmeshinertia="true": signed volumes, i.e. the exact solid of a closed mesh.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;  // unique positions (exact float equality merged)
  std::vector<Eigen::Vector3i> faces;     // indices into vertices, counter-clockwise from outside
};

// Reads a mesh file: binary or ASCII STL, or OBJ (polygons are split into triangles). All meshes
// in the file are merged. Throws InputError("path: what went wrong") when the file is missing,
// unreadable or holds no triangles.
TriangleMesh ReadMeshFile(const std::string& path);

enum class MeshInertiaMethod {
  kLegacy,  // MuJoCo 2.2.2 default (exactmeshinertia="false"), see the header comment
  kExact,   // signed tetrahedra: exact volume, centroid and inertia of the closed mesh
};

// What the compiler derives from a mesh (all in the scaled mesh's units, metres).
struct MeshMassProperties {
  Vec3 frame_pos = Vec3::Zero();        // centroid, in the (ref-transformed, scaled) file frame
  Quat frame_quat = Quat::Identity();   // principal axes in that frame; columns sorted by
                                        // decreasing principal moment, as MuJoCo sorts them
  double mesh_volume = 0.0;             // m^3, volume of the pyramids (signed for kExact)
  double geom_volume = 0.0;             // m^3, the volume a geom's mass is computed from:
                                        // equivalent box volume (kLegacy) or mesh_volume (kExact)
  Vec3 box_half_sizes = Vec3::Zero();   // m, equivalent inertia box in the principal frame
  Vec3 aabb_half_sizes = Vec3::Zero();  // m, max |coordinate| of the vertices in the principal frame

  // Diagonal inertia (principal frame, about the centroid) of a geom of mass `mass_kg` using this
  // mesh, as MuJoCo assigns it: the inertia of the equivalent box with that mass.
  Vec3 PrincipalInertia(double mass_kg) const;
};

// Compiles a mesh as MuJoCo does: applies refpos/refquat and scale to `mesh`, computes the mass
// properties with `density_for_checks` (MuJoCo uses the mesh's default-class geom density; it only
// matters for the validity checks) and leaves `mesh.vertices` expressed in the principal frame.
// Throws InputError(where: ...) for meshes with no area, no volume or an impossible inertia.
MeshMassProperties CompileMesh(TriangleMesh& mesh, const Vec3& refpos, const Quat& refquat,
                               const Vec3& scale, MeshInertiaMethod method,
                               double density_for_checks, const std::string& where);

}  // namespace rfb::sim
