// Owning handles for libmujoco's mjModel/mjData and compilation of model text with MuJoCo's own
// compiler. Only code inside sim/ includes this header (it exposes libmujoco types).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "sim/model/robot_model.h"
#include "sim/mujoco/mujoco222_compat.h"

namespace rfb::sim {

struct MjModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct MjDataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// Compiles MJCF or URDF text with mj_loadXML (through a temporary file that is removed again).
// `name_for_messages` names the source in errors. Throws InputError with MuJoCo's message.
MjModelPtr CompileMujocoText(const std::string& xml, const std::string& name_for_messages);

// Compiles a file as it is with mj_loadXML. Throws InputError with MuJoCo's message.
MjModelPtr CompileMujocoFile(const std::string& path);

// Compiles the 2.2.2-compatible equivalent of `compat`.
inline MjModelPtr CompileMujocoText(const CompatModel& compat) {
  return CompileMujocoText(compat.xml, compat.source_path);
}

// The kinematic tree of a compiled mjModel as a RobotModel: bodies (pose, mass, COM, full
// inertia), joints (type, anchor, axis, range, ref, armature, damping, frictionloss, stiffness),
// sites and joint actuators. Geoms, meshes and keyframes are not copied. Used to test sim/kin
// against libmujoco independently of the importers.
RobotModel RobotModelFromMujoco(const mjModel& model);

// The full body-frame inertia tensor MuJoCo represents as diagonal body_inertia in the frame
// body_iquat: R(iquat) * diag(inertia) * R(iquat)'.
Mat3 MujocoBodyInertia(const mjModel& model, int body);

}  // namespace rfb::sim
