// rfb retarget IN_DATASET --out DIR [--model FILE] [--ids a,b,... | --ids-file FILE] [--clips N]
//     [--velocity-limit | --joint-speed-limits FILE] [--fps 50] [--report] [--overwrite]
//   every clip of a HumanML3D-layout dataset -> a G1 reference motion (methods/retarget):
//     DIR/retarget.json          the settings (a rerun with other settings is refused)
//     DIR/motions/<id>.npz       the reference (reference_file.h: mjlab/BeyondMimic fields)
//     DIR/quality/<id>.json      its quality (quality.h); written last, so it marks the clip done
//   A rerun skips clips that are done (resume after an interruption); every file is written
//   atomically. --report adds DIR/report.json and DIR/report.md: per clip and pooled quality,
//   with the human source's Penetrate/Float/Skate beside the robot's. Quantities that hold by
//   construction (the robot's Penetrate: ground alignment; joint-limit violations: the IK's box
//   constraints) are reported under "by_construction" only, apart from those that can move.
// Progress goes to stderr (i/N, clips/s, frames/s, ETA), the summary to stdout.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/cli/commands.h"
#include "methods/motion/dataset.h"
#include "methods/motion/features.h"
#include "methods/retarget/joint_speed_limits.h"
#include "methods/retarget/quality.h"
#include "methods/retarget/reference_file.h"
#include "methods/retarget/retarget.h"
#include "sim/model/load_model.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/project_file.h"

namespace rfb::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kDefaultModel = "data/robots/g1/g1_29dof.xml";

struct RetargetArgs {
  std::string input, output, model = kDefaultModel, ids, ids_file, joint_speed_limits;
  int clips = 0;
  double fps = 50.0;
  bool velocity_limit = false, report = false, overwrite = false;
};

// Bumped when the quality files change: a directory made by another version is refused (its
// settings differ) instead of being read as if it had the new fields.
constexpr int kQualityVersion = 2;

const char* const kByConstructionWhy =
    "0 whatever the motion: the ground alignment puts the clip's lowest sole point on z = 0 (robot Penetrate), the IK's box "
    "constraints keep every joint in its range (joint-limit violations); not for regression baselines";

json ArtifactsJson(const metrics::PhysicsArtifacts& a) {
  return {{"penetrate_mm", a.penetrate_mm}, {"float_mm", a.float_mm}, {"skate_mm_per_frame", a.skate_mm}};
}
// The robot's artifacts without Penetrate (by construction; see ByConstructionJson).
json RobotArtifactsJson(const metrics::PhysicsArtifacts& a) {
  return {{"float_mm", a.float_mm}, {"skate_mm_per_frame", a.skate_mm}};
}
metrics::PhysicsArtifacts ArtifactsFromJson(const json& j, double penetrate_mm) {
  metrics::PhysicsArtifacts a;
  a.penetrate_mm = penetrate_mm;
  a.float_mm = j.at("float_mm").get<double>();
  a.skate_mm = j.at("skate_mm_per_frame").get<double>();
  return a;
}
json ByConstructionJson(long long violations, const metrics::PhysicsArtifacts& robot, const metrics::PhysicsArtifacts& soles) {
  return {{"why", kByConstructionWhy},
          {"joint_limit_violations", violations},
          {"robot_feet_penetrate_mm", robot.penetrate_mm},
          {"robot_sole_sites_penetrate_mm", soles.penetrate_mm}};
}

json QualityJson(const retarget::ClipQuality& q) {
  json keypoints = json::object();
  for (std::size_t k = 0; k < q.keypoint_names.size(); ++k)
    keypoints[q.keypoint_names[k]] = {{"mean_m", q.keypoint_mean_error_m[k]}, {"max_m", q.keypoint_max_error_m[k]}};
  json order = q.keypoint_names;
  return {{"id", q.id},
          {"frames", q.frames},
          {"source_frames", q.source_frames},
          {"height_ratio", q.height_ratio},
          {"ground_shift_m", q.ground_shift_m},
          {"keypoint_order", order},
          {"keypoint_error", keypoints},
          {"feet_mean_error_m", q.feet_mean_error_m},
          {"pelvis_mean_error_m", q.pelvis_mean_error_m},
          {"mean_error_m", q.mean_error_m},
          {"by_construction", ByConstructionJson(q.joint_limit_violations, q.robot, q.robot_sole_sites)},
          {"max_limit_excess_rad", q.max_limit_excess_rad},
          {"joint_limit_active_frames", q.joint_limit_active_frames},
          {"robot_feet", RobotArtifactsJson(q.robot)},
          {"robot_sole_sites", RobotArtifactsJson(q.robot_sole_sites)},
          {"human_feet", ArtifactsJson(q.human)},
          {"stances", q.stances},
          {"stances_over_1cm", q.stances_over_1cm},
          {"human_stances_over_1cm", q.human_stances_over_1cm},
          {"max_stance_drift_m", q.max_stance_drift_m},
          {"planted_foot_frames", q.planted_foot_frames},
          {"planted_float_frames", q.planted_float_frames},
          {"planted_sole_height_mean_m", q.planted_sole_height_mean_m},
          {"planted_sole_height_max_m", q.planted_sole_height_max_m},
          {"peak_joint_speed_rad_s", q.peak_joint_speed_rad_s},
          {"peak_joint", q.peak_joint},
          {"non_converged_frames", q.non_converged_frames},
          {"speed_limited_frames", q.speed_limited_frames},
          {"mean_iterations", q.mean_iterations}};
}

retarget::ClipQuality QualityFromJson(const json& j) {
  retarget::ClipQuality q;
  q.id = j.at("id").get<std::string>();
  q.frames = j.at("frames").get<int>();
  q.source_frames = j.at("source_frames").get<int>();
  q.height_ratio = j.at("height_ratio").get<double>();
  q.ground_shift_m = j.at("ground_shift_m").get<double>();
  q.keypoint_names = j.at("keypoint_order").get<std::vector<std::string>>();
  for (const std::string& name : q.keypoint_names) {
    q.keypoint_mean_error_m.push_back(j.at("keypoint_error").at(name).at("mean_m").get<double>());
    q.keypoint_max_error_m.push_back(j.at("keypoint_error").at(name).at("max_m").get<double>());
  }
  q.feet_mean_error_m = j.at("feet_mean_error_m").get<double>();
  q.pelvis_mean_error_m = j.at("pelvis_mean_error_m").get<double>();
  q.mean_error_m = j.at("mean_error_m").get<double>();
  const json& by_construction = j.at("by_construction");
  q.joint_limit_violations = by_construction.at("joint_limit_violations").get<int>();
  q.max_limit_excess_rad = j.at("max_limit_excess_rad").get<double>();
  q.joint_limit_active_frames = j.at("joint_limit_active_frames").get<int>();
  q.robot = ArtifactsFromJson(j.at("robot_feet"), by_construction.at("robot_feet_penetrate_mm").get<double>());
  q.robot_sole_sites = ArtifactsFromJson(j.at("robot_sole_sites"), by_construction.at("robot_sole_sites_penetrate_mm").get<double>());
  q.human = ArtifactsFromJson(j.at("human_feet"), j.at("human_feet").at("penetrate_mm").get<double>());
  q.stances = j.at("stances").get<int>();
  q.stances_over_1cm = j.at("stances_over_1cm").get<int>();
  q.human_stances_over_1cm = j.at("human_stances_over_1cm").get<int>();
  q.max_stance_drift_m = j.at("max_stance_drift_m").get<double>();
  q.planted_foot_frames = j.at("planted_foot_frames").get<int>();
  q.planted_float_frames = j.at("planted_float_frames").get<int>();
  q.planted_sole_height_mean_m = j.at("planted_sole_height_mean_m").get<double>();
  q.planted_sole_height_max_m = j.at("planted_sole_height_max_m").get<double>();
  q.peak_joint_speed_rad_s = j.at("peak_joint_speed_rad_s").get<double>();
  q.peak_joint = j.at("peak_joint").get<std::string>();
  q.non_converged_frames = j.at("non_converged_frames").get<std::vector<int>>();
  q.speed_limited_frames = j.at("speed_limited_frames").get<int>();
  q.mean_iterations = j.at("mean_iterations").get<double>();
  return q;
}

json SummaryJson(const retarget::QualitySummary& s) {
  json keypoints = json::object();
  for (std::size_t k = 0; k < s.keypoint_names.size(); ++k) keypoints[s.keypoint_names[k]] = s.keypoint_mean_error_m[k];
  return {{"clips", s.clips},
          {"frames", s.frames},
          {"keypoint_mean_error_m", keypoints},
          {"feet_mean_error_m", s.feet_mean_error_m},
          {"pelvis_mean_error_m", s.pelvis_mean_error_m},
          {"mean_error_m", s.mean_error_m},
          {"by_construction", ByConstructionJson(s.joint_limit_violations, s.robot, s.robot_sole_sites)},
          {"joint_limit_active_frames", s.joint_limit_active_frames},
          {"joint_limit_active_fraction", s.joint_limit_active_fraction},
          {"robot_feet", RobotArtifactsJson(s.robot)},
          {"robot_sole_sites", RobotArtifactsJson(s.robot_sole_sites)},
          {"human_feet", ArtifactsJson(s.human)},
          {"stances", s.stances},
          {"stances_over_1cm", s.stances_over_1cm},
          {"human_stances_over_1cm", s.human_stances_over_1cm},
          {"max_stance_drift_m", s.max_stance_drift_m},
          {"planted_foot_frames", s.planted_foot_frames},
          {"planted_float_frames", s.planted_float_frames},
          {"planted_float_fraction", s.planted_float_fraction},
          {"planted_sole_height_mean_m", s.planted_sole_height_mean_m},
          {"planted_sole_height_max_m", s.planted_sole_height_max_m},
          {"peak_joint_speed_rad_s", s.peak_joint_speed_rad_s},
          {"non_converged_frames", s.non_converged_frames},
          {"clips_with_non_converged_frames", s.clips_with_non_converged_frames},
          {"speed_limited_frames", s.speed_limited_frames}};
}

std::string ReportMarkdown(const retarget::QualitySummary& s, const std::vector<retarget::ClipQuality>& clips,
                           const std::string& input) {
  std::ostringstream md;
  char line[1024];
  md << "# Retargeting quality\n\n";
  md << "Source: `" << input << "`, " << s.clips << " clips, " << s.frames << " frames at the output rate.\n\n";
  md << "Keypoint error: distance of the G1 keypoint sites to the scaled human targets. Feet (Penetrate, "
        "Float in mm, Skate in mm per source frame): bench/metrics physics artifacts, robot heel and toe "
        "sites resampled to the source frame times, human HumanML3D feet.\n\n";
  md << "## Pooled\n\n| quantity | value |\n| --- | --- |\n";
  std::snprintf(line, sizeof line,
                "| mean keypoint error, feet | %.4f m |\n| mean keypoint error, pelvis | %.4f m |\n"
                "| mean keypoint error, all | %.4f m |\n| joint-limit violations (by construction: IK bounds) | %lld |\n"
                "| Penetrate robot (by construction: ground alignment) / human | %.3f / %.3f mm |\n| Float robot / human | %.3f / %.3f mm |\n"
                "| Skate robot / human | %.4f / %.4f mm/frame |\n| stances (> 1 cm drift: robot foot, human toe) | %d (%d, %d) |\n"
                "| largest stance drift | %.4f m |\n| peak joint speed | %.2f rad/s |\n"
                "| IK frames not converged | %lld (in %d clips) |\n| frames held by the speed limit | %lld |\n\n",
                s.feet_mean_error_m, s.pelvis_mean_error_m, s.mean_error_m, s.joint_limit_violations, s.robot.penetrate_mm,
                s.human.penetrate_mm, s.robot.float_mm, s.human.float_mm, s.robot.skate_mm, s.human.skate_mm, s.stances,
                s.stances_over_1cm, s.human_stances_over_1cm, s.max_stance_drift_m, s.peak_joint_speed_rad_s, s.non_converged_frames,
                s.clips_with_non_converged_frames, s.speed_limited_frames);
  md << line;
  std::snprintf(line, sizeof line,
                "Planted human feet: %lld frame-foot pairs; the robot foot's lowest sole point above 2 cm in %lld (%.2f %%), "
                "its height mean %.4f m, max %.4f m. Frames with a joint at a range bound: %lld (%.2f %%).\n\n",
                s.planted_foot_frames, s.planted_float_frames, 100.0 * s.planted_float_fraction, s.planted_sole_height_mean_m,
                s.planted_sole_height_max_m, s.joint_limit_active_frames, 100.0 * s.joint_limit_active_fraction);
  md << line;
  md << "Per keypoint (mean, m):";
  for (std::size_t k = 0; k < s.keypoint_names.size(); ++k) {
    std::snprintf(line, sizeof line, " %s %.4f%s", s.keypoint_names[k].c_str(), s.keypoint_mean_error_m[k],
                  k + 1 < s.keypoint_names.size() ? "," : ".\n\n");
    md << line;
  }
  md << "## Per clip\n\n| clip | frames | feet m | pelvis m | all m | limit viol. (by constr.) | pen. robot (by constr.)/human "
        "| float robot/human | skate robot/human | max stance drift m | planted float frames | peak speed rad/s | not converged |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const retarget::ClipQuality& q : clips) {
    std::snprintf(line, sizeof line,
                  "| %s | %d | %.4f | %.4f | %.4f | %d | %.2f / %.2f | %.2f / %.2f | %.3f / %.3f | %.4f | %d / %d | %.1f (%s) | %zu |\n",
                  q.id.c_str(), q.frames, q.feet_mean_error_m, q.pelvis_mean_error_m, q.mean_error_m,
                  q.joint_limit_violations, q.robot.penetrate_mm, q.human.penetrate_mm, q.robot.float_mm, q.human.float_mm,
                  q.robot.skate_mm, q.human.skate_mm, q.max_stance_drift_m, q.planted_float_frames, q.planted_foot_frames,
                  q.peak_joint_speed_rad_s, q.peak_joint.c_str(),
                  q.non_converged_frames.size());
    md << line;
  }
  return md.str();
}

std::vector<std::string> SplitIds(const std::string& list) {
  std::vector<std::string> ids;
  std::stringstream stream(list);
  for (std::string id; std::getline(stream, id, ',');)
    if (!id.empty()) ids.push_back(id);
  return ids;
}

void RunRetarget(const RetargetArgs& args) {
  if (!(args.fps > 0) || args.fps > 1000) ThrowInputError("--fps", 0, "expected a frame rate in (0, 1000]");
  if (args.clips < 0) ThrowInputError("--clips", 0, "expected a non-negative number of clips");
  retarget::RetargetOptions options;
  // The default model is the project's G1, found from the working directory or the binary.
  options.model_path = args.model == kDefaultModel ? FindProjectFile(args.model) : args.model;
  options.output_fps = args.fps;
  options.velocity_limit = args.velocity_limit || !args.joint_speed_limits.empty();
  if (!args.joint_speed_limits.empty())
    options.joint_speed_limits = retarget::LoadJointSpeedLimits(args.joint_speed_limits, sim::LoadRobotModel(options.model_path));
  const retarget::Retargeter retargeter(options);

  motion::LoadOptions list_options;
  list_options.features = list_options.joints = list_options.captions = false;
  list_options.ids = SplitIds(args.ids);
  if (!args.ids_file.empty()) {  // one id per line, as HumanML3D's split files
    std::ifstream in(args.ids_file);
    if (!in) ThrowInputError(args.ids_file, 0, "cannot read the id list");
    for (std::string id; std::getline(in, id);)
      if (!id.empty() && id.find_first_not_of(" \t\r") != std::string::npos) list_options.ids.push_back(id.substr(0, id.find_last_not_of(" \t\r") + 1));
    if (list_options.ids.empty()) ThrowInputError(args.ids_file, 0, "lists no clip ids");
  }
  const motion::Dataset listing = motion::LoadHumanML3D(args.input, list_options);
  std::vector<std::string> ids;
  for (const motion::MotionClip& clip : listing.clips) ids.push_back(clip.id);
  if (args.clips > 0 && static_cast<int>(ids.size()) > args.clips) ids.resize(args.clips);
  if (ids.empty()) ThrowInputError(args.input, 0, "no clips to retarget");

  const fs::path out(args.output);
  json settings = {{"model", fs::absolute(options.model_path).lexically_normal().string()},
                   {"input", fs::absolute(args.input).lexically_normal().string()},
                   {"output_fps", args.fps},
                   {"velocity_limit", options.velocity_limit},
                   {"max_joint_speed_rad_s", options.max_joint_speed},
                   {"max_iterations", options.max_iterations},
                   {"convergence_tolerance", options.convergence_tolerance},
                   {"quality_version", kQualityVersion}};
  // Only with per-joint limits, so that the settings of folders made without them still match.
  if (!options.joint_speed_limits.empty()) {
    settings.erase("max_joint_speed_rad_s");
    settings["joint_speed_limits_rad_s"] = options.joint_speed_limits;
  }
  const fs::path settings_path = out / "retarget.json";
  if (fs::exists(settings_path) && !args.overwrite) {
    const json previous = json::parse(ReadFileToString(settings_path.string()), nullptr, false);
    if (previous != settings)
      ThrowInputError(settings_path.string(), 0, "made with other settings; use another --out or --overwrite");
  }
  if (args.overwrite && fs::exists(out)) {
    fs::remove_all(out / "motions");
    fs::remove_all(out / "quality");
    fs::remove(out / "report.json");
    fs::remove(out / "report.md");
  }
  fs::create_directories(out / "motions");
  fs::create_directories(out / "quality");
  WriteFileAtomically(settings_path.string(), settings.dump(2) + "\n");

  const auto start = std::chrono::steady_clock::now();
  long long frames_done = 0;
  int retargeted = 0, skipped = 0;
  double last_print = -1.0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string& id = ids[i];
    const fs::path quality_path = out / "quality" / (id + ".json");
    if (fs::exists(quality_path) && fs::exists(out / "motions" / (id + ".npz"))) {
      ++skipped;
      continue;
    }
    motion::LoadOptions clip_options;
    clip_options.captions = false;
    clip_options.ids = {id};
    motion::Dataset one = motion::LoadHumanML3D(args.input, clip_options);
    motion::MotionClip& clip = one.clips.at(0);
    if (clip.joints.rows() == 0 && clip.features.rows() > 0) clip.joints = motion::JointsFromFeatures(clip.features, id);
    const std::string source = (fs::path(args.input) / "new_joints" / (id + ".npy")).string();
    const retarget::ReferenceMotion reference = retargeter.Retarget(clip.joints, source);
    const retarget::ClipQuality quality =
        retarget::EvaluateReference(id, reference, clip.joints, options.input_fps, retargeter.model());
    retarget::WriteReferenceNpz((out / "motions" / (id + ".npz")).string(), reference);
    WriteFileAtomically(quality_path.string(), QualityJson(quality).dump(2) + "\n");
    ++retargeted;
    frames_done += reference.num_frames();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed - last_print >= 1.0 || i + 1 == ids.size()) {
      last_print = elapsed;
      const double rate = retargeted / std::max(elapsed, 1e-9);
      const double eta = (ids.size() - i - 1) / std::max(rate, 1e-9);
      std::fprintf(stderr, "retarget: %zu/%zu %s (%.1f clips/s, %.0f frames/s, ETA %.0f s)\n", i + 1, ids.size(), id.c_str(),
                   rate, frames_done / std::max(elapsed, 1e-9), eta);
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("retarget: %d clips retargeted (%lld frames at %.4g fps) in %.2f s, %d already done -> %s\n", retargeted,
              frames_done, args.fps, seconds, skipped, args.output.c_str());

  // Pooled quality over every selected clip (including those done by an earlier run).
  std::vector<retarget::ClipQuality> qualities;
  for (const std::string& id : ids) {
    const std::string path = (out / "quality" / (id + ".json")).string();
    const json j = json::parse(ReadFileToString(path), nullptr, false);
    if (j.is_discarded()) ThrowInputError(path, 0, "not valid JSON (delete it to retarget the clip again)");
    qualities.push_back(QualityFromJson(j));
  }
  const retarget::QualitySummary summary = retarget::SummarizeQuality(qualities);
  std::printf("retarget: keypoint error feet %.4f m, pelvis %.4f m, all %.4f m; skate robot %.4f / human %.4f mm/frame; "
              "planted human feet: robot sole above 2 cm in %lld of %lld, mean height %.4f m; by construction: joint-limit "
              "violations %lld, robot penetrate %.3f mm\n",
              summary.feet_mean_error_m, summary.pelvis_mean_error_m, summary.mean_error_m, summary.robot.skate_mm,
              summary.human.skate_mm, summary.planted_float_frames, summary.planted_foot_frames, summary.planted_sole_height_mean_m,
              summary.joint_limit_violations, summary.robot.penetrate_mm);
  if (summary.non_converged_frames > 0)
    std::printf("retarget: WARNING: %lld frames in %d clips did not converge (listed per clip in quality/<id>.json)\n",
                summary.non_converged_frames, summary.clips_with_non_converged_frames);
  if (args.report) {
    json clips_json = json::array();
    for (const retarget::ClipQuality& q : qualities) clips_json.push_back(QualityJson(q));
    const json report = {{"settings", settings}, {"summary", SummaryJson(summary)}, {"clips", clips_json}};
    WriteFileAtomically((out / "report.json").string(), report.dump(2) + "\n");
    WriteFileAtomically((out / "report.md").string(), ReportMarkdown(summary, qualities, args.input));
    std::printf("retarget: report -> %s, %s\n", (out / "report.json").string().c_str(), (out / "report.md").string().c_str());
  }
}

void AddRetargetCommands(CLI::App& app) {
  auto args = std::make_shared<RetargetArgs>();
  auto* cmd = app.add_subcommand("retarget", "human motion dataset -> G1 reference motions (GMR-style IK)");
  cmd->add_option("dataset", args->input, "HumanML3D-layout dataset directory")->required();
  cmd->add_option("--out", args->output, "output directory (resumed when it exists)")->required();
  cmd->add_option("--model", args->model, "G1 MJCF with the keypoint and sole sites")->capture_default_str();
  cmd->add_option("--ids", args->ids, "comma-separated clip ids (default: all)");
  cmd->add_option("--ids-file", args->ids_file, "a file of clip ids, one per line (e.g. rfb motion policy-split's policy_train.txt)");
  cmd->add_option("--clips", args->clips, "at most this many clips (0 = all)")->capture_default_str();
  cmd->add_option("--fps", args->fps, "output frame rate")->capture_default_str();
  cmd->add_flag("--velocity-limit", args->velocity_limit, "limit joint speeds to 3 pi rad/s (GMR's option)");
  cmd->add_option("--joint-speed-limits", args->joint_speed_limits,
                  "limit each joint's speed to its own limit from this TOML file (e.g. data/robots/g1/joint_speed_limits.toml, "
                  "the G1's motor limits)");
  cmd->add_flag("--report", args->report, "write report.json and report.md (per clip and pooled quality)");
  cmd->add_flag("--overwrite", args->overwrite, "discard earlier results in --out");
  cmd->callback([args] { RunRetarget(*args); });
}

}  // namespace

const CommandRegistrar kRegisterRetarget("retarget", &AddRetargetCommands);

}  // namespace rfb::cli
