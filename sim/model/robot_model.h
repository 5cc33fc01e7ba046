// sim::RobotModel: a kinematic tree as plain data, with every default already resolved.
//
// Importers (sim/mjcf, sim/urdf) produce it; kinematics (sim/kin) and the simulation backends
// (sim/bullet, sim/mujoco) consume it. It follows MuJoCo's compiled-model conventions so that a
// model can be compared field by field with libmujoco's mjModel:
//   - body 0 is the world body; every other body has a parent with a smaller index;
//   - positions in metres, angles in radians, quaternions (w, x, y, z), Z-up world;
//   - joint and site frames are expressed in their body's frame, body frames in the parent's;
//   - qpos layout: free joint = 3 position + 4 quaternion (wxyz), ball = 4 quaternion,
//     hinge and slide = 1; qvel layout: free = 3 linear (world) + 3 angular (body), ball = 3, else 1.
// No field here depends on a simulator.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace rfb::sim {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;  // Eigen stores (x, y, z, w); construct with Quat(w, x, y, z).
using VecX = Eigen::VectorXd;

enum class JointType { kFree, kBall, kSlide, kHinge };
enum class GeomType { kPlane, kSphere, kCapsule, kCylinder, kBox, kEllipsoid, kMesh };
enum class Integrator { kEuler, kRK4, kImplicit, kImplicitFast };
// Actuator kinds we model. kMotor: force = gear * ctrl. kPosition: force = kp*(ctrl - q) - kv*qdot.
// kVelocity: force = kv*(ctrl - qdot).
enum class ActuatorType { kMotor, kPosition, kVelocity };

const char* ToString(JointType type);
const char* ToString(GeomType type);
const char* ToString(Integrator integrator);
const char* ToString(ActuatorType type);

// Where an element came from, for error messages ("g1.xml:120"). Empty when built in code.
struct SourceLocation {
  std::string file;
  int line = 0;
  std::string ToString() const;
};

// Mass properties of a body about its centre of mass, in the body frame.
struct Inertial {
  double mass = 0.0;                  // kg
  Vec3 com = Vec3::Zero();            // centre of mass in the body frame, m
  Mat3 inertia = Mat3::Zero();        // full inertia tensor about the COM, body-frame axes, kg m^2
};

struct Body {
  std::string name;
  int parent = -1;                    // index into RobotModel::bodies; -1 only for the world body
  Vec3 pos = Vec3::Zero();            // frame origin in the parent frame
  Quat quat = Quat::Identity();       // frame orientation in the parent frame
  Inertial inertial;
  bool mocap = false;                 // MuJoCo mocap body (kinematic, not simulated)
  std::vector<int> joints;            // indices into RobotModel::joints, in declaration order
  std::vector<int> geoms;             // indices into RobotModel::geoms
  std::vector<int> sites;             // indices into RobotModel::sites
  SourceLocation source;
};

struct Joint {
  std::string name;
  JointType type = JointType::kHinge;
  int body = -1;                      // the body this joint moves (relative to its parent)
  Vec3 pos = Vec3::Zero();            // joint anchor in the body frame (hinge, ball)
  Vec3 axis = Vec3::UnitZ();          // unit axis in the body frame (hinge, slide)
  bool limited = false;
  double range[2] = {0.0, 0.0};       // rad (hinge) or m (slide); for ball: [0, max angle]
  double ref = 0.0;                   // qpos value of the reference configuration
  double armature = 0.0;              // rotor inertia reflected at the joint, kg m^2 (or kg)
  double damping = 0.0;               // viscous, N m s/rad
  double frictionloss = 0.0;          // Coulomb friction, N m
  double stiffness = 0.0;             // passive spring, N m/rad
  double springref = 0.0;             // spring rest position
  double margin = 0.0;                // limit activation distance, rad or m (MuJoCo margin)
  // Constraint softness of the joint limit and of frictionloss (MuJoCo solref/solimp;
  // defaults are MuJoCo's).
  double solref_limit[2] = {0.02, 1.0};
  double solimp_limit[5] = {0.9, 0.95, 0.001, 0.5, 2.0};
  double solref_friction[2] = {0.02, 1.0};
  double solimp_friction[5] = {0.9, 0.95, 0.001, 0.5, 2.0};
  // Actuator force limit at this joint (MuJoCo 3 actuatorfrcrange), N m or N.
  bool actuator_force_limited = false;
  double actuator_force_range[2] = {0.0, 0.0};
  int qpos_address = -1;              // first index of this joint in qpos
  int dof_address = -1;               // first index of this joint in qvel
  SourceLocation source;

  int qpos_size() const;              // 7, 4, 1
  int dof_size() const;               // 6, 3, 1
};

struct Mesh {
  std::string name;
  std::string file;                   // resolved absolute or working-directory-relative path
  Vec3 scale = Vec3::Ones();
  // Vertices after scaling, expressed in the mesh's own inertial frame: MuJoCo recentres a mesh
  // on its centroid and rotates it onto its principal axes when compiling (sim/mesh/mesh.h), and
  // moves every geom that uses it by that frame, so Geom::pos/quat of a mesh geom already include
  // it. `frame_pos`/`frame_quat` is that frame in the (scaled) file frame: a geom's pose as the
  // file wrote it is Geom pose * inverse(frame).
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;
  Vec3 frame_pos = Vec3::Zero();
  Quat frame_quat = Quat::Identity();
  SourceLocation source;
};

struct Geom {
  std::string name;
  GeomType type = GeomType::kSphere;
  int body = -1;
  // MuJoCo semantics: sphere (r), capsule (r, half-length), cylinder (r, half-length),
  // box (half-sizes), ellipsoid (radii), plane (half-x, half-y, grid spacing), mesh (unused).
  Vec3 size = Vec3::Zero();
  Vec3 pos = Vec3::Zero();            // in the body frame (fromto already converted)
  Quat quat = Quat::Identity();       // capsules and cylinders lie along the local z axis
  int mesh = -1;                      // index into RobotModel::meshes for kMesh
  int contype = 1;
  int conaffinity = 1;
  int condim = 3;
  Vec3 friction{1.0, 0.005, 0.0001};  // sliding, torsional, rolling
  int priority = 0;
  double density = 1000.0;            // kg/m^3, used only when mass comes from geometry
  std::optional<double> mass;         // explicit geom mass, overrides density
  double margin = 0.0;
  double gap = 0.0;                   // contacts within margin - gap are not active (MuJoCo gap)
  // Contact softness and mixing (MuJoCo solref, solimp, solmix; defaults are MuJoCo's).
  double solref[2] = {0.02, 1.0};
  double solimp[5] = {0.9, 0.95, 0.001, 0.5, 2.0};
  double solmix = 1.0;
  int group = 0;
  Eigen::Vector4d rgba{0.5, 0.5, 0.5, 1.0};
  SourceLocation source;

  bool collides() const { return contype != 0 || conaffinity != 0; }
};

struct Site {
  std::string name;
  int body = -1;
  Vec3 pos = Vec3::Zero();            // in the body frame
  Quat quat = Quat::Identity();
  Vec3 size{0.005, 0.005, 0.005};
  SourceLocation source;
};

struct Actuator {
  std::string name;
  ActuatorType type = ActuatorType::kMotor;
  int joint = -1;                     // transmission: the driven joint
  double gear = 1.0;
  double kp = 0.0;                    // kPosition
  double kv = 0.0;                    // kPosition (damping) and kVelocity
  bool ctrl_limited = false;
  double ctrl_range[2] = {0.0, 0.0};
  bool force_limited = false;
  double force_range[2] = {0.0, 0.0};
  SourceLocation source;
};

struct Keyframe {
  std::string name;
  double time = 0.0;
  VecX qpos;                          // size nq (filled with the reference qpos where omitted)
  VecX qvel;                          // size nv
  VecX ctrl;                          // size nu
};

enum class FrictionCone { kPyramidal, kElliptic };

struct Options {
  double timestep = 0.002;            // s
  Vec3 gravity{0.0, 0.0, -9.81};      // m/s^2
  Integrator integrator = Integrator::kEuler;
  int iterations = 100;               // solver iterations (informative for the backends)
  FrictionCone cone = FrictionCone::kPyramidal;  // MuJoCo option cone
  double impratio = 1.0;              // frictional-to-normal impedance ratio (MuJoCo impratio)
};

// A pair of bodies whose geoms never collide with each other (MuJoCo <contact><exclude>).
struct ContactExclude {
  int body1 = -1;                     // indices into RobotModel::bodies
  int body2 = -1;
  SourceLocation source;
};

// Warnings collected while importing: things not understood that do not change the physics.
struct ImportWarning {
  SourceLocation source;
  std::string message;
};

struct RobotModel {
  std::string name;
  std::string source_file;
  Options options;
  std::vector<Body> bodies;           // bodies[0] is the world
  std::vector<Joint> joints;
  std::vector<Geom> geoms;
  std::vector<Site> sites;
  std::vector<Mesh> meshes;
  std::vector<Actuator> actuators;
  std::vector<Keyframe> keyframes;
  std::vector<ContactExclude> contact_excludes;
  std::vector<ImportWarning> warnings;

  int nq() const;                     // sum of joint qpos sizes
  int nv() const;                     // sum of joint dof sizes
  int nu() const { return static_cast<int>(actuators.size()); }
  double TotalMass() const;

  // Index lookups by name; -1 when absent.
  int FindBody(const std::string& name) const;
  int FindJoint(const std::string& name) const;
  int FindSite(const std::string& name) const;
  int FindActuator(const std::string& name) const;
  int FindGeom(const std::string& name) const;

  // The reference configuration (MuJoCo qpos0): free joints at the body's pose with identity
  // rotation offset, ball joints identity, hinge/slide at `ref`.
  VecX ReferenceQpos() const;

  // Assigns qpos/dof addresses in body order and checks structural invariants (parents before
  // children, indices in range, unit quaternions, positive-definite inertia for bodies with mass,
  // non-zero joint axes). Throws InputError naming the element's source on the first violation.
  void Finalize();
};

}  // namespace rfb::sim
