// Robot reference clips from files, for the tracking environment (sim/env/reference_clip.h):
//   - mjlab/BeyondMimic motion .npz files, as `rfb retarget` writes them (DIR/motions/<id>.npz,
//     with joint_names/body_names) and as mjlab's tools write them (without names: the model's
//     hinge joints and bodies in model order are assumed, and the sizes must match);
//   - Unitree's LAFAN1-retargeting CSV layout (REFERENCES.md §4a: no header, one row per frame,
//     x y z qx qy qz qw q_1..q_29), resampled to 50 fps (positions and joints linear, the root
//     orientation by slerp), body poses by forward kinematics, velocities by differences.
// A clip's id is its file name without the extension; it is also the id of the human clip it came
// from (human_clip, at HumanML3D's 20 fps) for files from `rfb retarget`.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sim/env/reference_clip.h"
#include "sim/model/robot_model.h"

namespace rfb::retarget {

// Throws InputError naming the file and the field for a missing or malformed field.
sim::ReferenceClip LoadReferenceNpz(const std::string& path, const sim::RobotModel& model);

// Every .npz in `dir` (or in `dir`/motions when `dir` is an `rfb retarget` output), sorted by id;
// `ids`, when not empty, keeps those only (an id without a file is an InputError). Categories from
// `categories` ("<id> <category>" per line, the dataset layout's categories.txt) when given.
std::vector<sim::ReferenceClip> LoadReferenceLibrary(const std::string& dir, const sim::RobotModel& model,
                                                     const std::vector<std::string>& ids = {},
                                                     const std::string& categories = "");

// The clips a training config names in its [references] table:
//   [references]
//   motions = "refs/"            # a folder of .npz clips (or an `rfb retarget` output), relative to the file
//   ids = ["000001", ...]        # optional: these clips only
//   ids_file = "policy_train.txt"  # optional: these clips only, one id per line
//   categories = "categories.txt"  # optional
// or several sources as [[references]] tables (each with these keys), concatenated in order;
// a clip id in two sources is an error.
// Throws InputError "file:line: key 'references.x': ..." for a missing table or a bad entry.
std::vector<sim::ReferenceClip> LoadReferencesFromConfig(const std::string& config_path, const sim::RobotModel& model);

// One Unitree-layout CSV at `fps` -> a 50 fps reference (the model must have a free joint and
// 29 hinge joints in the CSV's order).
sim::ReferenceClip ImportG1Csv(const std::string& path, double fps, const sim::RobotModel& model, double output_fps = 50.0);

// The mjlab/BeyondMimic .npz of a clip (float32 fields, names as '<U' arrays), written atomically.
void WriteReferenceClipNpz(const std::string& path, const sim::ReferenceClip& clip);

// "<id> <category>" lines -> map (InputError naming file:line for a malformed line).
std::map<std::string, std::string> ReadCategories(const std::string& path);

}  // namespace rfb::retarget
