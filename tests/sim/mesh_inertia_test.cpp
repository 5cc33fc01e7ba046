// sim/mesh: reading STL/OBJ and the mass properties MuJoCo's compiler derives from meshes.
// Exact values come from the voxels the test meshes are made of.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <fstream>

#include "sim/mesh/mesh.h"
#include "sim/util/error.h"
#include "tests/sim/mesh_test_shapes.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

using test::Voxel;

struct VoxelSolid {
  double volume = 0;
  Vec3 centroid = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();  // per unit density, about the centroid
};

// Volume, centroid and inertia of a union of boxes, from the box formulas.
VoxelSolid IntegrateVoxels(const std::vector<Voxel>& voxels, const Vec3& cell, const Vec3& offset) {
  VoxelSolid s;
  const double v = cell.prod();
  for (const auto& [i, j, k] : voxels) s.centroid += v * (offset + cell.cwiseProduct(Vec3(i + 0.5, j + 0.5, k + 0.5)));
  s.volume = v * voxels.size();
  s.centroid /= s.volume;
  for (const auto& [i, j, k] : voxels) {
    const Vec3 c = offset + cell.cwiseProduct(Vec3(i + 0.5, j + 0.5, k + 0.5)) - s.centroid;
    const Vec3 own(v * (cell[1] * cell[1] + cell[2] * cell[2]) / 12, v * (cell[0] * cell[0] + cell[2] * cell[2]) / 12,
                   v * (cell[0] * cell[0] + cell[1] * cell[1]) / 12);
    s.inertia += Mat3(own.asDiagonal()) + v * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
  }
  return s;
}

Vec3 DecreasingEigenvalues(const Mat3& m) {
  Eigen::SelfAdjointEigenSolver<Mat3> eig(m);
  return eig.eigenvalues().reverse();
}

const Vec3 kCell(0.1, 0.05, 0.08);
const Vec3 kOffset(0.03, -0.02, 0.01);

TEST(MeshRead, BinaryAsciiAndObjGiveTheSameMesh) {
  const std::string dir = test::TempDir();
  const auto tris = test::VoxelSurface(test::LShape(), kCell, kOffset);
  test::WriteBinaryStl(dir + "/l.stl", tris);
  test::WriteAsciiStl(dir + "/l_ascii.stl", tris);
  test::WriteObj(dir + "/l.obj", tris);
  std::vector<MeshMassProperties> props;
  for (const char* name : {"/l.stl", "/l_ascii.stl", "/l.obj"}) {
    TriangleMesh mesh = ReadMeshFile(dir + name);
    EXPECT_EQ(mesh.vertices.size(), 20u) << name;  // shared corners merged
    EXPECT_EQ(mesh.faces.size(), tris.size()) << name;
    props.push_back(CompileMesh(mesh, Vec3::Zero(), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kExact, 1000, name));
  }
  for (size_t i = 1; i < props.size(); ++i) {
    EXPECT_NEAR(props[i].mesh_volume, props[0].mesh_volume, 1e-15);
    EXPECT_LT((props[i].frame_pos - props[0].frame_pos).norm(), 1e-12);
    EXPECT_LT((props[i].box_half_sizes - props[0].box_half_sizes).norm(), 1e-12);
  }
}

TEST(MeshInertia, ExactMethodMatchesTheVoxelIntegrals) {
  const std::string dir = test::TempDir();
  for (const auto& voxels : {test::LShape(), test::Ring()}) {
    test::WriteBinaryStl(dir + "/m.stl", test::VoxelSurface(voxels, kCell, kOffset));
    TriangleMesh mesh = ReadMeshFile(dir + "/m.stl");
    const MeshMassProperties p =
        CompileMesh(mesh, Vec3::Zero(), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kExact, 1000, "m");
    const VoxelSolid s = IntegrateVoxels(voxels, kCell, kOffset);
    EXPECT_NEAR(p.mesh_volume / s.volume, 1.0, 1e-6);
    EXPECT_NEAR(p.geom_volume, p.mesh_volume, 0.0);
    EXPECT_LT((p.frame_pos - s.centroid).norm(), 1e-7);
    const Vec3 expected = DecreasingEigenvalues(s.inertia) / s.volume;  // per unit mass
    const Vec3 got = p.PrincipalInertia(1.0);
    EXPECT_LT((got - expected).norm() / expected.norm(), 1e-6) << got.transpose() << " vs " << expected.transpose();
    // The frame's axes carry the moments: R diag R^T is the voxel tensor.
    const Mat3 r = p.frame_quat.toRotationMatrix();
    const Mat3 full = r * got.asDiagonal() * r.transpose() * s.volume;
    EXPECT_LT((full - s.inertia).norm() / s.inertia.norm(), 1e-5);
    // Vertices are left in the principal frame: compiling again finds the identity frame.
    const MeshMassProperties again =
        CompileMesh(mesh, Vec3::Zero(), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kExact, 1000, "m");
    EXPECT_LT(again.frame_pos.norm(), 1e-7);
    EXPECT_LT((again.PrincipalInertia(1.0) - got).norm() / got.norm(), 1e-6);
  }
}

TEST(MeshInertia, LegacyEqualsExactForAConvexMesh) {
  const std::string dir = test::TempDir();
  test::WriteBinaryStl(dir + "/box.stl", test::VoxelSurface({{0, 0, 0}}, Vec3(0.2, 0.1, 0.06), Vec3(0.5, 0.2, -0.1)));
  TriangleMesh a = ReadMeshFile(dir + "/box.stl");
  TriangleMesh b = a;
  const auto legacy = CompileMesh(a, Vec3::Zero(), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kLegacy, 1000, "box");
  const auto exact = CompileMesh(b, Vec3::Zero(), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kExact, 1000, "box");
  EXPECT_NEAR(legacy.geom_volume, 0.2 * 0.1 * 0.06, 1e-9);
  EXPECT_NEAR(legacy.geom_volume / exact.geom_volume, 1.0, 1e-6);  // float vertices
  EXPECT_LT((legacy.frame_pos - Vec3(0.6, 0.25, -0.07)).norm(), 1e-7);
  // Equivalent box of a box is the box itself (half sizes sorted by decreasing moment).
  EXPECT_NEAR(legacy.box_half_sizes[0], 0.03, 1e-7);
  EXPECT_NEAR(legacy.box_half_sizes[1], 0.05, 1e-7);
  EXPECT_NEAR(legacy.box_half_sizes[2], 0.1, 1e-7);
}

TEST(MeshInertia, LegacyMassComesFromTheEquivalentBoxForNonConvexMeshes) {
  const std::string dir = test::TempDir();
  test::WriteBinaryStl(dir + "/ring.stl", test::VoxelSurface(test::Ring(), Vec3(0.1, 0.1, 0.05), Vec3::Zero()));
  TriangleMesh mesh = ReadMeshFile(dir + "/ring.stl");
  const auto p = CompileMesh(mesh, Vec3::Zero(), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kLegacy, 1000, "ring");
  // |volume| pyramids from the face centroid (in the hole) count the inner walls twice.
  EXPECT_GT(p.mesh_volume, 8 * 0.1 * 0.1 * 0.05 * 1.1);
  EXPECT_NEAR(p.geom_volume, 8 * p.box_half_sizes.prod(), 1e-15);
  EXPECT_NE(p.geom_volume, p.mesh_volume);
  // The box with this mass has the principal moments of the mesh (per unit mass).
  const Vec3 b = p.box_half_sizes;
  EXPECT_NEAR(p.PrincipalInertia(3.0)[2], 3.0 * (b[0] * b[0] + b[1] * b[1]) / 3, 1e-15);
  EXPECT_LT((p.frame_pos - Vec3(0.15, 0.15, 0.025)).norm(), 1e-7);
}

TEST(MeshInertia, ScaleAndMirroringKeepTheSolidInsideOut) {
  const std::string dir = test::TempDir();
  test::WriteBinaryStl(dir + "/l.stl", test::VoxelSurface(test::LShape(), kCell, kOffset));
  const TriangleMesh original = ReadMeshFile(dir + "/l.stl");
  const VoxelSolid s = IntegrateVoxels(test::LShape(), kCell, kOffset);
  TriangleMesh mirrored = original;
  const auto p = CompileMesh(mirrored, Vec3::Zero(), Quat::Identity(), Vec3(-2, 1, 1), MeshInertiaMethod::kExact, 1000, "l");
  EXPECT_NEAR(p.mesh_volume / (2 * s.volume), 1.0, 1e-6);
  EXPECT_NEAR(p.frame_pos.x(), -2 * s.centroid.x(), 1e-7);
  EXPECT_NEAR(p.frame_pos.y(), s.centroid.y(), 1e-7);
  // refpos moves the frame the other way.
  TriangleMesh shifted = original;
  const auto q = CompileMesh(shifted, Vec3(0.01, 0, 0), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kExact, 1000, "l");
  EXPECT_NEAR(q.frame_pos.x(), s.centroid.x() - 0.01, 1e-7);
}

TEST(MeshRead, BadFilesAreInputErrorsNamingTheFile) {
  const std::string dir = test::TempDir();
  EXPECT_THROW(ReadMeshFile(dir + "/missing.stl"), InputError);
  std::ofstream(dir + "/junk.stl") << "this is not a mesh\n";
  try {
    ReadMeshFile(dir + "/junk.stl");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.stl"), std::string::npos) << e.what();
  }
  // A flat (zero-volume) mesh cannot give an inertia.
  std::vector<test::Triangle> flat = {{Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 1, 0)},
                                      {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0, 1, 0), Eigen::Vector3f(1, 1, 0)}};
  test::WriteBinaryStl(dir + "/flat.stl", flat);
  TriangleMesh mesh = ReadMeshFile(dir + "/flat.stl");
  mesh.vertices.emplace_back(2, 2, 0);
  EXPECT_THROW(CompileMesh(mesh, Vec3::Zero(), Quat::Identity(), Vec3::Ones(), MeshInertiaMethod::kExact, 1000, "flat"),
               InputError);
}

}  // namespace
}  // namespace rfb::sim
