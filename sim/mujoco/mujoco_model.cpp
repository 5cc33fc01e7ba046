#include "sim/mujoco/mujoco_model.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>

#include "sim/util/error.h"

namespace rfb::sim {

namespace {

// Removes the file when it goes out of scope.
struct TemporaryFile {
  std::filesystem::path path;
  ~TemporaryFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

std::filesystem::path UniqueTemporaryPath() {
  static std::atomic<int> counter{0};
  return std::filesystem::temp_directory_path() /
         ("rfb-mujoco-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".xml");
}

MjModelPtr LoadOrThrow(const std::string& path, const std::string& name_for_messages) {
  char error[1024] = "";
  mjModel* model = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (model == nullptr) {
    std::string message = error;
    for (char& c : message)
      if (c == '\n') c = ' ';
    throw InputError(name_for_messages + ": MuJoCo 2.2.2 could not compile it: " + message);
  }
  return MjModelPtr(model);
}

Quat QuatAt(const mjtNum* wxyz) { return Quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]); }
Vec3 Vec3At(const mjtNum* xyz) { return Vec3(xyz[0], xyz[1], xyz[2]); }

std::string NameOf(const mjModel& model, mjtObj type, int id) {
  const char* name = mj_id2name(&model, type, id);
  return name ? name : "";
}

}  // namespace

MjModelPtr CompileMujocoText(const std::string& xml, const std::string& name_for_messages) {
  TemporaryFile file{UniqueTemporaryPath()};
  {
    std::ofstream out(file.path);
    out << xml;
    if (!out) throw std::runtime_error("cannot write temporary file " + file.path.string());
  }
  return LoadOrThrow(file.path.string(), name_for_messages);
}

MjModelPtr CompileMujocoFile(const std::string& path) { return LoadOrThrow(path, path); }

Mat3 MujocoBodyInertia(const mjModel& model, int body) {
  const Mat3 R = QuatAt(model.body_iquat + 4 * body).normalized().toRotationMatrix();
  const Vec3 diagonal = Vec3At(model.body_inertia + 3 * body);
  return R * diagonal.asDiagonal() * R.transpose();
}

RobotModel RobotModelFromMujoco(const mjModel& m) {
  RobotModel robot;
  robot.name = "mujoco";
  robot.options.timestep = m.opt.timestep;
  robot.options.gravity = Vec3At(m.opt.gravity);
  robot.bodies.resize(m.nbody);
  for (int b = 0; b < m.nbody; ++b) {
    Body& body = robot.bodies[b];
    body.name = NameOf(m, mjOBJ_BODY, b);
    body.parent = b == 0 ? -1 : m.body_parentid[b];
    body.pos = Vec3At(m.body_pos + 3 * b);
    body.quat = QuatAt(m.body_quat + 4 * b).normalized();
    body.mocap = m.body_mocapid[b] >= 0;
    body.inertial.mass = m.body_mass[b];
    body.inertial.com = Vec3At(m.body_ipos + 3 * b);
    body.inertial.inertia = MujocoBodyInertia(m, b);
  }
  robot.joints.resize(m.njnt);
  for (int j = 0; j < m.njnt; ++j) {
    Joint& joint = robot.joints[j];
    joint.name = NameOf(m, mjOBJ_JOINT, j);
    switch (m.jnt_type[j]) {
      case mjJNT_FREE: joint.type = JointType::kFree; break;
      case mjJNT_BALL: joint.type = JointType::kBall; break;
      case mjJNT_SLIDE: joint.type = JointType::kSlide; break;
      default: joint.type = JointType::kHinge;
    }
    joint.body = m.jnt_bodyid[j];
    joint.pos = Vec3At(m.jnt_pos + 3 * j);
    joint.axis = Vec3At(m.jnt_axis + 3 * j);
    joint.limited = m.jnt_limited[j] != 0;
    joint.range[0] = m.jnt_range[2 * j];
    joint.range[1] = m.jnt_range[2 * j + 1];
    const int qadr = m.jnt_qposadr[j];
    const int dadr = m.jnt_dofadr[j];
    if (joint.type == JointType::kHinge || joint.type == JointType::kSlide) {
      joint.ref = m.qpos0[qadr];
      joint.springref = m.qpos_spring[qadr];
    }
    joint.armature = m.dof_armature[dadr];
    joint.damping = m.dof_damping[dadr];
    joint.frictionloss = m.dof_frictionloss[dadr];
    joint.stiffness = m.jnt_stiffness[j];
    robot.bodies[joint.body].joints.push_back(j);
  }
  for (int s = 0; s < m.nsite; ++s) {
    Site site;
    site.name = NameOf(m, mjOBJ_SITE, s);
    site.body = m.site_bodyid[s];
    site.pos = Vec3At(m.site_pos + 3 * s);
    site.quat = QuatAt(m.site_quat + 4 * s).normalized();
    robot.bodies[site.body].sites.push_back(s);
    robot.sites.push_back(site);
  }
  for (int a = 0; a < m.nu; ++a) {
    if (m.actuator_trntype[a] != mjTRN_JOINT) continue;
    Actuator actuator;
    actuator.name = NameOf(m, mjOBJ_ACTUATOR, a);
    actuator.joint = m.actuator_trnid[2 * a];
    actuator.gear = m.actuator_gear[6 * a];
    const mjtNum* gain = m.actuator_gainprm + mjNGAIN * a;
    const mjtNum* bias = m.actuator_biasprm + mjNBIAS * a;
    if (m.actuator_biastype[a] == mjBIAS_AFFINE && bias[1] != 0) {
      actuator.type = ActuatorType::kPosition;
      actuator.kp = gain[0];
      actuator.kv = -bias[2];
    } else if (m.actuator_biastype[a] == mjBIAS_AFFINE) {
      actuator.type = ActuatorType::kVelocity;
      actuator.kv = gain[0];
    }
    actuator.ctrl_limited = m.actuator_ctrllimited[a] != 0;
    actuator.ctrl_range[0] = m.actuator_ctrlrange[2 * a];
    actuator.ctrl_range[1] = m.actuator_ctrlrange[2 * a + 1];
    actuator.force_limited = m.actuator_forcelimited[a] != 0;
    actuator.force_range[0] = m.actuator_forcerange[2 * a];
    actuator.force_range[1] = m.actuator_forcerange[2 * a + 1];
    robot.actuators.push_back(actuator);
  }
  robot.Finalize();
  return robot;
}

}  // namespace rfb::sim
