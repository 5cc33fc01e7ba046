// A MuJoCo 2.2.2-compatible equivalent of a model file, made without the project's importer.
//
// libmujoco 2.2.2 (Debian bookworm) rejects attributes that today's models use (REFERENCES.md
// §2). MakeMujoco222Compatible rewrites the source XML text (includes inlined) so that 2.2.2's
// own compiler accepts it while every quantity the parity checks compare keeps its meaning:
//   - autolimits: MuJoCo 3 defaults it to true; 2.2.2 to false. Made explicit (true) unless set.
//   - integrator="implicitfast" -> "implicit" (the same model; only the integrator differs).
//   - joint actuatorfrcrange/actuatorfrclimited -> forcerange/forcelimited on the actuators that
//     drive that joint (divided by the gear; intersected with an existing forcerange).
//   - position actuator inheritrange -> an explicit ctrlrange from the joint range.
//   - position actuator dampratio -> kv = dampratio * 2 * sqrt(kp * M0 / gear^2), with M0 the
//     joint's diagonal of the mass matrix (armature included) at qpos0, computed by 2.2.2 itself.
//   - position actuator kv (not in 2.2.2) -> a <general> actuator with the same gain and bias.
//   - solver-only options (ls_iterations, ls_tolerance, eulerdamp, ...) and sensors 2.2.2 does
//     not know (jointactuatorfrc, ...) are dropped; each drop is recorded with a note.
//   - meshdir/texturedir made absolute, so the rewritten file can be compiled from anywhere.
// URDF files are read by 2.2.2 as they are; the only optional rewrite is a floating base (a
// "world" link and a floating joint to the root link), used to check LoadUrdf's option of that
// name against MuJoCo's own URDF compiler.
//
// Defaults are resolved by a small resolver of its own (class, childclass, nested classes), for
// the few attributes the translation needs. Limits: an attribute given to an actuator default of
// a different kind (e.g. kp in <default><general>) is not seen for a <position>.
#pragma once

#include <string>
#include <vector>

namespace rfb::sim {

struct CompatChange {
  std::string kind;     // short key for summaries: "actuatorfrcrange", "sensor", "integrator", ...
  std::string where;    // "file.xml:120 joint 'left_knee_joint'"
  std::string change;   // what was done, in words
};

struct CompatModel {
  std::string source_path;
  bool is_urdf = false;
  std::string xml;                   // the 2.2.2-compatible text
  std::vector<CompatChange> changes;
};

struct CompatOptions {
  bool urdf_floating_base = false;   // see UrdfOptions::floating_base
  std::string urdf_floating_joint_name = "floating_base_joint";
};

// Throws InputError on unreadable or malformed input (missing include, include cycle, ...).
CompatModel MakeMujoco222Compatible(const std::string& path, const CompatOptions& options = {});

}  // namespace rfb::sim
