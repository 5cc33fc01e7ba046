// sim/mujoco/mjcf_writer: the model the MuJoCo backend compiles from a RobotModel equals, field
// by field, what libmujoco 2.2.2 compiles from the source file itself (through sim/mujoco's
// 2.2.2 compatibility rewrite, which does not use the project's importer).
#ifdef RFB_WITH_MUJOCO  // the whole file asks libmujoco
#include <gtest/gtest.h>

#include <filesystem>

#include "sim/mjcf/mjcf_importer.h"
#include "sim/mujoco/mjcf_writer.h"
#include "sim/mujoco/mujoco_model.h"
#include "sim/mujoco/mujoco_simulator.h"
#include "tests/sim/mujoco_test_models.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

bool Collides(const mjModel* m, int g) { return m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0; }

void ExpectNear(const mjtNum* a, const mjtNum* b, int n, double tolerance, const std::string& what) {
  for (int k = 0; k < n; ++k) EXPECT_NEAR(a[k], b[k], tolerance) << what << "[" << k << "]";
}

// Quaternions are equal up to sign.
void ExpectSameRotation(const mjtNum* a, const mjtNum* b, double tolerance, const std::string& what) {
  double dot = 0.0;
  for (int k = 0; k < 4; ++k) dot += a[k] * b[k];
  EXPECT_NEAR(std::abs(dot), 1.0, tolerance) << what;
}

void CompareWithSource(const std::string& path) {
  const RobotModel model = LoadMjcf(path);
  SimulatorOptions options;
  options.ground_plane = false;
  options.timestep = 0.0;
  const MujocoSimulator sim(model, options);
  const mjModel* ours = sim.mj_model();
  const MjModelPtr reference = CompileMujocoText(MakeMujoco222Compatible(path));
  const mjModel* ref = reference.get();

  ASSERT_EQ(ours->nbody, ref->nbody);
  ASSERT_EQ(ours->njnt, ref->njnt);
  ASSERT_EQ(ours->nq, ref->nq);
  ASSERT_EQ(ours->nv, ref->nv);
  EXPECT_EQ(ours->opt.timestep, ref->opt.timestep);
  ExpectNear(ours->opt.gravity, ref->opt.gravity, 3, 0.0, "gravity");
  for (int b = 1; b < ref->nbody; ++b) {
    const std::string name = std::string(ref->names + ref->name_bodyadr[b]);
    EXPECT_EQ(std::string(ours->names + ours->name_bodyadr[b]), name);
    ExpectNear(ours->body_pos + 3 * b, ref->body_pos + 3 * b, 3, 1e-12, name + " pos");
    ExpectSameRotation(ours->body_quat + 4 * b, ref->body_quat + 4 * b, 1e-12, name + " quat");
    EXPECT_NEAR(ours->body_mass[b], ref->body_mass[b], 1e-12) << name;
    ExpectNear(ours->body_ipos + 3 * b, ref->body_ipos + 3 * b, 3, 1e-9, name + " ipos");
    ExpectNear(ours->body_inertia + 3 * b, ref->body_inertia + 3 * b, 3, 1e-9, name + " inertia");
  }
  for (int j = 0; j < ref->njnt; ++j) {
    const std::string name = std::string(ref->names + ref->name_jntadr[j]);
    EXPECT_EQ(std::string(ours->names + ours->name_jntadr[j]), name);
    EXPECT_EQ(ours->jnt_type[j], ref->jnt_type[j]) << name;
    EXPECT_EQ(ours->jnt_limited[j], ref->jnt_limited[j]) << name;
    ExpectNear(ours->jnt_range + 2 * j, ref->jnt_range + 2 * j, 2, 1e-12, name + " range");
    ExpectNear(ours->jnt_axis + 3 * j, ref->jnt_axis + 3 * j, 3, 1e-12, name + " axis");
    ExpectNear(ours->jnt_pos + 3 * j, ref->jnt_pos + 3 * j, 3, 1e-12, name + " pos");
    ExpectNear(ours->jnt_solref + mjNREF * j, ref->jnt_solref + mjNREF * j, mjNREF, 1e-12, name + " solref");
  }
  for (int d = 0; d < ref->nv; ++d) {
    EXPECT_NEAR(ours->dof_armature[d], ref->dof_armature[d], 1e-12) << d;
    EXPECT_NEAR(ours->dof_damping[d], ref->dof_damping[d], 1e-12) << d;
    EXPECT_NEAR(ours->dof_frictionloss[d], ref->dof_frictionloss[d], 1e-12) << d;
  }
  EXPECT_EQ(ours->nexclude, ref->nexclude);
  // Collision geoms (visual geoms are left out of the simulated model), in order per body.
  std::vector<int> ours_g, ref_g;
  for (int g = 0; g < ours->ngeom; ++g)
    if (Collides(ours, g)) ours_g.push_back(g);
  for (int g = 0; g < ref->ngeom; ++g)
    if (Collides(ref, g)) ref_g.push_back(g);
  ASSERT_EQ(ours_g.size(), ref_g.size());
  for (size_t i = 0; i < ref_g.size(); ++i) {
    const int a = ours_g[i], r = ref_g[i];
    const std::string what = "collision geom " + std::to_string(i) + " of body " + std::to_string(ref->geom_bodyid[r]);
    EXPECT_EQ(ours->geom_bodyid[a], ref->geom_bodyid[r]) << what;
    EXPECT_EQ(ours->geom_type[a], ref->geom_type[r]) << what;
    EXPECT_EQ(ours->geom_contype[a], ref->geom_contype[r]) << what;
    EXPECT_EQ(ours->geom_conaffinity[a], ref->geom_conaffinity[r]) << what;
    EXPECT_EQ(ours->geom_condim[a], ref->geom_condim[r]) << what;
    EXPECT_EQ(ours->geom_priority[a], ref->geom_priority[r]) << what;
    ExpectNear(ours->geom_friction + 3 * a, ref->geom_friction + 3 * r, 3, 1e-12, what + " friction");
    // Mesh geoms: MuJoCo moves the geom to the mesh's centroid frame, computed here from the
    // RobotModel's vertices instead of the STL file; equal to float precision.
    const bool mesh = ref->geom_type[r] == mjGEOM_MESH;
    ExpectNear(ours->geom_size + 3 * a, ref->geom_size + 3 * r, 3, mesh ? 1e-5 : 1e-12, what + " size");
    ExpectNear(ours->geom_pos + 3 * a, ref->geom_pos + 3 * r, 3, mesh ? 1e-5 : 1e-12, what + " pos");
    if (mesh) {
      EXPECT_NEAR(ours->geom_rbound[a], ref->geom_rbound[r], 1e-5) << what;
    } else {
      ExpectSameRotation(ours->geom_quat + 4 * a, ref->geom_quat + 4 * r, 1e-12, what + " quat");
    }
  }
}

TEST(MujocoWriter, ProjectG1MatchesMujocosOwnCompile) {
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  CompareWithSource(path);
}

TEST(MujocoWriter, MjlabCapsuleG1MatchesMujocosOwnCompile) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_mjlab_capsules.xml");
  CompareWithSource(path);
}

TEST(MujocoWriter, UnitreeMeshG1MatchesMujocosOwnCompile) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof.xml");
  CompareWithSource(path);
}

TEST(MujocoWriter, ContactExcludesAreKept) {
  // Two stacked free boxes: with their pair excluded, the upper one falls through the lower one.
  RobotModel model = test::EmptyModel("stack");
  for (int i = 0; i < 2; ++i) {
    const int b = test::AddBody(model, "box" + std::to_string(i), 0, Vec3(0, 0, 0.1 + 0.25 * i), 1.0, Vec3::Constant(0.1));
    test::AddJoint(model, b, JointType::kFree, "free" + std::to_string(i));
    test::AddGeom(model, b, GeomType::kBox, Vec3::Constant(0.1));
  }
  model.contact_excludes.push_back({1, 2, {}});
  model.Finalize();
  const MujocoSimulator sim(model, SimulatorOptions());
  EXPECT_EQ(sim.mj_model()->nexclude, 1);
  MujocoSimulator stepping(model, SimulatorOptions());
  ASSERT_EQ(stepping.Step(500), StepStatus::kOk);
  EXPECT_NEAR(stepping.qpos()[9], 0.1, 5e-3);
}

TEST(MujocoWriter, OnlyAttributesMujoco222Knows) {
  const RobotModel model = test::MiniWalker();
  MjcfWriterOptions options;
  const MjcfDocument doc = WriteMjcf(model, options);
  for (const char* absent : {"actuatorfrcrange", "implicitfast", "autolimits=\"true\"", "<actuator"})
    EXPECT_EQ(doc.xml.find(absent), std::string::npos) << absent;
  EXPECT_NE(doc.xml.find("limited=\"true\""), std::string::npos);
  // The document compiles with libmujoco as it is, from a directory too.
  const std::string dir = test::TempDir();
  WriteMjcfToDirectory(doc, dir);
  EXPECT_NO_THROW(CompileMujocoFile(dir + "/model.xml"));
}

TEST(MujocoWriter, MeshesTravelAsBinaryStl) {
  RobotModel model = test::FreeBox(1.0, Vec3::Constant(0.1), 1.0);
  Mesh tetra;
  tetra.name = "tetra";
  tetra.vertices = {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}, {0, 0, 0.1f}};
  tetra.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  model.meshes.push_back(tetra);
  model.geoms[0].type = GeomType::kMesh;
  model.geoms[0].mesh = 0;
  const MjcfDocument doc = WriteMjcf(model, MjcfWriterOptions());
  ASSERT_EQ(doc.assets.size(), 1u);
  EXPECT_EQ(doc.assets[0].second.size(), 84u + 50u * 4u);
  const MujocoSimulator sim(model, SimulatorOptions());
  EXPECT_EQ(sim.mj_model()->nmeshvert, 4);
  // A visual-only mesh geom is left out, and so is its mesh.
  model.geoms[0].contype = model.geoms[0].conaffinity = 0;
  EXPECT_TRUE(WriteMjcf(model, MjcfWriterOptions()).assets.empty());
}

}  // namespace
}  // namespace rfb::sim
#endif  // RFB_WITH_MUJOCO
