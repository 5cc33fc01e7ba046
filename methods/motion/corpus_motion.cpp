#include "methods/motion/corpus_motion.h"

#include <algorithm>
#include <array>
#include <functional>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rfb::motion::corpus {
namespace {

constexpr double kDt = kFrameTime;
constexpr double kStanceExtension = 0.99;  // a planted leg never straightens beyond this (hip-ankle / leg)
constexpr double kSwingExtension = 0.995;
constexpr double kToeOut = 0.06;           // rad, feet turned slightly outwards

double Clamp01(double x) { return std::clamp(x, 0.0, 1.0); }
double Smooth(double x) {
  x = Clamp01(x);
  return x * x * (3.0 - 2.0 * x);
}
double MinJerk(double x) {
  x = Clamp01(x);
  return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}
int Frames(double seconds) { return std::max(1, static_cast<int>(std::lround(seconds / kDt))); }
double SideSign(Side side) { return side == kLeft ? 1.0 : -1.0; }
Side Other(Side side) { return side == kLeft ? kRight : kLeft; }
Vector3d Mirror(const Vector3d& left, Side side) {
  return side == kLeft ? left : Vector3d(-left.x(), left.y(), left.z());
}
Vector3d Flat(Vector3d v) {
  v.y() = 0.0;
  return v;
}

// Cubic Hermite on [0, T] seconds from (p0, v0) to (p1, v1).
double Hermite(double p0, double v0, double p1, double v1, double duration, double t) {
  if (duration <= 0.0) return p1;
  const double s = t / duration;
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * duration * v0 + (-2 * s3 + 3 * s2) * p1 +
         (s3 - s2) * duration * v1;
}

double SoftMin(double a, double b, double k) {
  const double lo = std::min(a, b);
  const double gap = std::abs(a - b);
  return lo - k * std::log1p(std::exp(-gap / k));
}

// Highest pelvis height at which every foot in world coordinates (planted or swinging) stays within
// `extension` of the leg length. *constrained = false when no foot constrains the pelvis.
double ReachLimit(const BodyShape& body, const PoseFrame& pose, double extension, bool* constrained) {
  double limit = std::numeric_limits<double>::infinity();
  *constrained = false;
  const Eigen::Matrix3d pelvis_rotation = PelvisRotation(pose);
  const double reach = extension * body.LegLength();
  for (Side side : {kLeft, kRight}) {
    const FootPose& foot = pose.foot[side];
    if (foot.relative_weight > 0.0) continue;  // moves with the pelvis
    *constrained = true;
    const Vector3d hip_offset = pelvis_rotation * Mirror(body.hip_offset, side);
    const Vector3d hip_flat = Flat(pose.pelvis + hip_offset);
    const double horizontal = (hip_flat - Flat(foot.world)).norm();
    const double slack = foot.planted ? 0.0 : foot.reach_slack;
    if (horizontal >= reach + slack) return -std::numeric_limits<double>::infinity();
    const double vertical = horizontal < reach ? std::sqrt(reach * reach - horizontal * horizontal) : 0.0;
    limit = std::min(limit, foot.world.y() + vertical + slack - hip_offset.y());
  }
  return limit;
}

double AngleLerp(double a, double b, double u) {
  double d = std::remainder(b - a, 2.0 * M_PI);
  return a + u * d;
}

}  // namespace

// --- Rng ------------------------------------------------------------------------------------

std::uint64_t Rng::Next() { return stream_.Next(); }
double Rng::Uniform() { return stream_.Uniform(); }
double Rng::Uniform(double lo, double hi) { return stream_.Uniform(lo, hi); }
int Rng::Int(int lo, int hi) {
  if (hi <= lo) return lo;
  const auto span = static_cast<std::uint64_t>(hi - lo + 1);
  return lo + static_cast<int>(Next() % span);
}
bool Rng::Chance(double probability) { return Uniform() < probability; }

std::uint64_t ClipSeed(std::uint64_t corpus_seed, std::uint64_t clip_index) {
  Rng mix(corpus_seed * 0x2545F4914F6CDD1DULL + clip_index);
  mix.Next();
  return mix.Next() ^ (clip_index * 0x9e3779b97f4a7c15ULL);
}

// --- Families -------------------------------------------------------------------------------

const char* FamilyName(Family family) {
  switch (family) {
    case Family::kWalk: return "walk";
    case Family::kJog: return "jog";
    case Family::kRun: return "run";
    case Family::kSideStep: return "side_step";
    case Family::kTurn: return "turn";
    case Family::kWalkCircle: return "walk_circle";
    case Family::kMarch: return "march_in_place";
    case Family::kSquat: return "squat";
    case Family::kLunge: return "lunge";
    case Family::kJumpInPlace: return "jump_in_place";
    case Family::kJumpForward: return "jump_forward";
    case Family::kJumpingJacks: return "jumping_jacks";
    case Family::kHop: return "hop_one_leg";
    case Family::kFrontKick: return "front_kick";
    case Family::kSideKick: return "side_kick";
    case Family::kJab: return "jab";
    case Family::kPunch: return "punch";
    case Family::kUppercut: return "uppercut";
    case Family::kBoxingCombo: return "boxing_combo";
    case Family::kWave: return "wave";
    case Family::kWaveBoth: return "wave_both";
    case Family::kRaiseArms: return "raise_arms";
    case Family::kClap: return "clap";
    case Family::kBow: return "bow";
    case Family::kStretch: return "stretch";
    case Family::kBalance: return "balance_one_leg";
    case Family::kDance: return "dance_step";
    case Family::kArmCircles: return "arm_circles";
    case Family::kToeTouch: return "toe_touch";
    case Family::kLookAround: return "look_around";
    case Family::kSwim: return "swim";
    case Family::kViolin: return "violin";
    case Family::kCarryBox: return "carry_box";
    case Family::kClimbLadder: return "climb_ladder";
    case Family::kCount: break;
  }
  return "?";
}

bool IsFlaggedFamily(Family family) {
  return family == Family::kSwim || family == Family::kViolin || family == Family::kCarryBox ||
         family == Family::kClimbLadder;
}

const char* FlagName(Family family) {
  if (family == Family::kSwim || family == Family::kClimbLadder) return "non_grounded";
  if (family == Family::kViolin || family == Family::kCarryBox) return "object_interaction";
  return "grounded";
}

// --- Paths ----------------------------------------------------------------------------------

struct ClipBuilder::Path {
  enum Kind { kStraight, kArc, kInPlace } kind = kStraight;
  Vector3d start = Vector3d::Zero();
  double heading0 = 0.0;
  Vector3d direction = Vector3d::UnitZ();  // world, straight paths
  double length = 0.0;                     // m (straight, arc) or rad (in place)
  double radius = 1.0;                     // arc
  double turn_sign = 1.0;                  // arc and in place: +1 turns left

  void At(double progress, Vector3d* position, double* heading) const {
    const double s = progress * length;
    switch (kind) {
      case kStraight:
        *position = start + s * direction;
        *heading = heading0;
        break;
      case kArc: {
        *heading = heading0 + turn_sign * s / radius;
        const Vector3d center = start + turn_sign * radius * HeadingLeft(heading0);
        *position = center - turn_sign * radius * HeadingLeft(*heading);
        break;
      }
      case kInPlace:
        *position = start;
        *heading = heading0 + turn_sign * s;
        break;
    }
  }
};

// --- Builder basics -------------------------------------------------------------------------

ClipBuilder::ClipBuilder(const BodyShape& body, double stance_width_m, std::uint64_t seed, const StancePosture& posture)
    : body_(body), half_width_(0.5 * stance_width_m), rng_(seed), posture_(posture) {
  foot_position_[kLeft] = Vector3d(half_width_, body_.ankle_height, 0.0);
  foot_position_[kRight] = Vector3d(-half_width_, body_.ankle_height, 0.0);
  foot_yaw_[kLeft] = kToeOut;
  foot_yaw_[kRight] = -kToeOut;
  const double lateral = half_width_ - body_.hip_offset.x();
  const double reach = posture_.rest_extension * body_.LegLength();
  const double forward = posture_.pelvis_forward;
  rest_height_ =
      body_.ankle_height + std::sqrt(reach * reach - lateral * lateral - forward * forward) - body_.hip_offset.y();
}

Vector3d ClipBuilder::RestPelvis() const {
  Vector3d mid = 0.5 * (foot_position_[kLeft] + foot_position_[kRight]);
  mid.y() = rest_height_ + 0.5 * (foot_position_[kLeft].y() + foot_position_[kRight].y()) - body_.ankle_height;
  return mid;
}

PoseFrame ClipBuilder::RestPose() const {
  PoseFrame pose;
  pose.pelvis = RestPelvis();
  pose.heading = heading_;
  pose.desired_height = pose.pelvis.y();
  for (Side side : {kLeft, kRight}) {
    pose.foot[side].world = foot_position_[side];
    pose.foot[side].yaw = foot_yaw_[side];
    pose.foot[side].planted = true;
    pose.arm[side] = HangingArm(body_, side);
  }
  return pose;
}

int ClipBuilder::Append(int count) {
  const int first = num_frames();
  const PoseFrame rest = RestPose();
  frames_.insert(frames_.end(), static_cast<size_t>(std::max(0, count)), rest);
  return first;
}

void ClipBuilder::Idle(int count) { Append(count); }

void ClipBuilder::PlantStep(Side side, int liftoff, int touchdown, const Vector3d& target, double yaw, double lift,
                            double pitch_amplitude) {
  const Vector3d from = foot_position_[side];
  const double from_yaw = foot_yaw_[side];
  const int span = std::max(1, touchdown - liftoff);
  for (int f = liftoff + 1; f < touchdown && f < num_frames(); ++f) {
    const double s = static_cast<double>(f - liftoff) / span;
    // Lift off vertically first and set down vertically last: no sliding near the ground.
    const double u = MinJerk((s - 0.12) / 0.76);
    FootPose& foot = frames_[f].foot[side];
    foot.world = from + u * (target - from);
    // Rise early (peak at 42% of the swing), as the heel does after toe-off.
    foot.world.y() += lift * std::sin(M_PI * std::pow(s, 0.8));
    foot.relative_weight = 0.0;
    foot.yaw = AngleLerp(from_yaw, yaw, u);
    foot.pitch = pitch_amplitude * std::sin(2.0 * M_PI * s);
    foot.planted = false;
    foot.reach_slack = 0.5 * (1.0 - Smooth((s - 0.25) / 0.5));
  }
  for (int f = std::max(touchdown, 0); f < num_frames(); ++f) {
    FootPose& foot = frames_[f].foot[side];
    foot.world = target;
    foot.relative_weight = 0.0;
    foot.yaw = yaw;
    foot.pitch = 0.0;
    foot.planted = true;
  }
  foot_position_[side] = target;
  foot_yaw_[side] = yaw;
}

void ClipBuilder::SwingWithBody(Side side, int liftoff, int touchdown, const Vector3d& from, const Vector3d& to) {
  // The swing foot moves relative to the body (from behind the hip to ahead of it) rather than
  // straight across the world, so that it stays within reach when the body moves fast. It still
  // leaves and reaches the ground with zero velocity: lift-off and set-down are vertical.
  const int span = touchdown - liftoff;
  if (span < 2) return;
  auto pelvis_at = [&](double t) {  // pelvis xz at a fractional frame
    const int f0 = std::clamp(static_cast<int>(std::floor(t)), 0, num_frames() - 1);
    const int f1 = std::min(f0 + 1, num_frames() - 1);
    const double u = t - std::floor(t);
    return Flat((1.0 - u) * frames_[f0].pelvis + u * frames_[f1].pelvis);
  };
  auto velocity_at = [&](double t) { return Vector3d((pelvis_at(t + 0.5) - pelvis_at(t - 0.5)) / kDt); };
  constexpr double kLift = 0.12, kSet = 0.88;
  const double a = liftoff + kLift * span, b = liftoff + kSet * span;
  const Vector3d rel0 = Flat(from) - pelvis_at(a), rel1 = Flat(to) - pelvis_at(b);
  const Vector3d v0 = -velocity_at(a), v1 = -velocity_at(b);
  const double duration = (b - a) * kDt;
  for (int f = liftoff + 1; f < touchdown && f < num_frames(); ++f) {
    const double s = static_cast<double>(f - liftoff) / span;
    Vector3d xz;
    if (s <= kLift) {
      xz = Flat(from);
    } else if (s >= kSet) {
      xz = Flat(to);
    } else {
      const double t = (f - a) * kDt;
      const Vector3d pelvis = pelvis_at(f);
      for (int axis : {0, 2}) xz[axis] = pelvis[axis] + Hermite(rel0[axis], v0[axis], rel1[axis], v1[axis], duration, t);
      xz.y() = 0.0;
    }
    FootPose& foot = frames_[f].foot[side];
    foot.world.x() = xz.x();
    foot.world.z() = xz.z();
  }
}

void ClipBuilder::ApplyPelvisKeys(const std::vector<PelvisKey>& keys, int first, int last) {
  if (keys.empty()) return;
  for (int f = first; f <= last && f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    Vector3d position;
    double heading;
    if (f <= keys.front().frame) {
      position = keys.front().position;
      heading = keys.front().heading;
    } else if (f >= keys.back().frame) {
      position = keys.back().position;
      heading = keys.back().heading;
    } else {
      size_t k = 0;
      while (k + 1 < keys.size() && keys[k + 1].frame < f) ++k;
      const PelvisKey& a = keys[k];
      const PelvisKey& b = keys[k + 1];
      const double duration = (b.frame - a.frame) * kDt;
      const double t = (f - a.frame) * kDt;
      for (int axis : {0, 2}) {
        position[axis] = Hermite(a.position[axis], a.velocity[axis], b.position[axis], b.velocity[axis], duration, t);
      }
      heading = Hermite(a.heading, a.heading_rate, b.heading, b.heading_rate, duration, t);
    }
    pose.pelvis.x() = position.x();
    pose.pelvis.z() = position.z();
    pose.heading = heading;
  }
}

void ClipBuilder::SetDesiredHeight(int first, int last, double height) {
  for (int f = std::max(0, first); f <= last && f < num_frames(); ++f) frames_[f].desired_height = height;
}

double ClipBuilder::Envelope(int frame, int first, int last, int ramp) const {
  if (frame < first || frame > last) return 0.0;
  const double r = std::max(1, ramp);
  return Smooth((frame - first) / r) * Smooth((last - frame) / r);
}

void ClipBuilder::BlendArms(int first, int last, int ramp, const ArmPose (&arms)[2]) {
  for (int f = first; f <= last && f < num_frames(); ++f) {
    const double w = Envelope(f, first, last, ramp);
    for (Side side : {kLeft, kRight}) frames_[f].arm[side] = BlendArm(frames_[f].arm[side], arms[side], w);
  }
}

void ClipBuilder::AddFlight(int takeoff, int landing, int push, int absorb) {
  flights_.push_back({takeoff, landing, push, absorb});
}

// --- Gait core ------------------------------------------------------------------------------

ClipBuilder::GaitProfile ClipBuilder::MakeProfile(const std::vector<GaitStep>& steps, int first, int end,
                                                   int ramp_up_end, int ramp_down_start) {
  const int t0 = steps.front().liftoff;
  int t1 = t0;
  for (const GaitStep& step : steps) t1 = std::max(t1, step.touchdown);
  const double total = std::max(1, t1 - t0);
  double ramp_up = std::max(1, ramp_up_end - t0);
  double ramp_down = std::max(1, t1 - ramp_down_start);
  if (ramp_up + ramp_down > total) {
    const double scale = total / (ramp_up + ramp_down);
    ramp_up *= scale;
    ramp_down *= scale;
  }
  auto fraction = [&](double t) {
    if (t <= 0 || t >= total) return 0.0;
    if (t < ramp_up) return Smooth(t / ramp_up);
    if (t <= total - ramp_down) return 1.0;
    return Smooth((total - t) / ramp_down);
  };
  // Frames in which both feet are in the air.
  const int count = end - first + 1;
  std::vector<char> airborne_left(static_cast<size_t>(count), 0), airborne_right(static_cast<size_t>(count), 0);
  for (const GaitStep& step : steps) {
    auto& air = step.side == kLeft ? airborne_left : airborne_right;
    for (int f = step.liftoff + 1; f < step.touchdown; ++f) {
      if (f >= first && f <= end) air[static_cast<size_t>(f - first)] = 1;
    }
  }
  GaitProfile profile;
  profile.first = first;
  profile.speed.resize(static_cast<size_t>(count));
  std::vector<double> distance(static_cast<size_t>(count), 0.0);
  double held = 0.0;
  for (int i = 0; i < count; ++i) {
    const bool flight = airborne_left[static_cast<size_t>(i)] && airborne_right[static_cast<size_t>(i)];
    const bool landing = i > 0 && airborne_left[static_cast<size_t>(i - 1)] && airborne_right[static_cast<size_t>(i - 1)];
    double v = fraction(first + i - t0);
    // From the last frame on the ground to the first one back: one constant velocity.
    if (flight || landing) v = held;
    else held = v;
    profile.speed[static_cast<size_t>(i)] = v;
    if (i > 0) {
      const double previous = profile.speed[static_cast<size_t>(i - 1)];
      distance[static_cast<size_t>(i)] = distance[static_cast<size_t>(i - 1)] + (flight || landing ? v : 0.5 * (v + previous));
    }
  }
  profile.distance_frames = distance.back();
  profile.progress.resize(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    profile.progress[static_cast<size_t>(i)] = profile.distance_frames > 0 ? distance[static_cast<size_t>(i)] / profile.distance_frames : 0.0;
  }
  return profile;
}

void ClipBuilder::RunGait(const Path& path, const std::vector<GaitStep>& steps, const GaitProfile& profile, int end,
                          double arm_swing, double lean, double desired_height, bool march) {
  const int first = profile.first;
  auto at = [&](int frame) { return static_cast<size_t>(std::clamp(frame - first, 0, static_cast<int>(profile.progress.size()) - 1)); };
  auto progress = [&](double frame) {
    // Linear between frames (mid-stance times may fall between two frames).
    const int f0 = static_cast<int>(std::floor(frame));
    const double u = frame - f0;
    return (1.0 - u) * profile.progress[at(f0)] + u * profile.progress[at(f0 + 1)];
  };
  auto speed_fraction = [&](int frame) { return profile.speed[at(frame)]; };

  const double rest = rest_height_;
  for (int f = first; f <= end && f < num_frames(); ++f) {
    Vector3d position;
    double heading;
    path.At(profile.progress[at(f)], &position, &heading);
    PoseFrame& pose = frames_[f];
    pose.pelvis.x() = position.x();
    pose.pelvis.z() = position.z();
    const double r = speed_fraction(f);
    pose.heading = heading + posture_.travel_yaw * r;
    pose.desired_height = rest + (desired_height - rest) * r;
    pose.spine_bend.x() += lean * r;
    pose.pelvis_tilt.x() += posture_.hip_lean * lean * r;
  }

  // Footsteps: each foot lands where the path will put its side at mid-stance; the last step of
  // each foot lands in the final standing position.
  Vector3d end_position;
  double end_heading;
  path.At(1.0, &end_position, &end_heading);
  for (size_t i = 0; i < steps.size(); ++i) {
    const GaitStep& step = steps[i];
    int next_liftoff = -1;
    for (size_t j = i + 1; j < steps.size(); ++j) {
      if (steps[j].side == step.side) {
        next_liftoff = steps[j].liftoff;
        break;
      }
    }
    Vector3d position;
    double heading;
    double lateral = step.lateral;
    if (next_liftoff < 0) {
      position = end_position;
      heading = end_heading;
      lateral = SideSign(step.side) * half_width_;
    } else {
      path.At(progress(0.5 * (step.touchdown + next_liftoff)), &position, &heading);
    }
    Vector3d target = position + lateral * HeadingLeft(heading);
    target.y() = body_.ankle_height;
    const double yaw = heading + SideSign(step.side) * kToeOut;
    const Vector3d from = foot_position_[step.side];
    PlantStep(step.side, step.liftoff, step.touchdown, target, yaw, step.lift, march ? 0.1 : 0.3);
    SwingWithBody(step.side, step.liftoff, step.touchdown, from, target);
  }
  heading_ = end_heading;

  // Flight phases: frames where neither foot is planted.
  for (int f = first; f <= end && f < num_frames(); ++f) {
    if (frames_[f].foot[kLeft].planted || frames_[f].foot[kRight].planted) continue;
    const int takeoff = f - 1;
    int landing = f;
    while (landing < num_frames() && !frames_[landing].foot[kLeft].planted && !frames_[landing].foot[kRight].planted) {
      ++landing;
    }
    int push = 0;
    while (takeoff - push > first && push < 8 &&
           (frames_[takeoff - push - 1].foot[kLeft].planted || frames_[takeoff - push - 1].foot[kRight].planted)) {
      ++push;
    }
    int absorb = 0;
    while (landing + absorb + 1 < num_frames() && absorb < 8 &&
           (frames_[landing + absorb + 1].foot[kLeft].planted || frames_[landing + absorb + 1].foot[kRight].planted)) {
      ++absorb;
    }
    AddFlight(takeoff, landing, std::max(1, push), std::max(1, absorb));
    f = landing;
  }

  // Arms swing against the legs (a leg forward -> the other side's arm forward).
  double max_lift = 1e-6;
  for (const GaitStep& step : steps) max_lift = std::max(max_lift, step.lift);
  for (int f = first; f <= end && f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double r = speed_fraction(f);
    const Vector3d forward = HeadingForward(pose.heading);
    for (Side side : {kLeft, kRight}) {
      const Vector3d other = pose.foot[Other(side)].world;
      double drive;
      if (march) {
        drive = (other.y() - body_.ankle_height) / max_lift - 0.3;
      } else {
        drive = (other - pose.pelvis).dot(forward) / (0.5 * body_.LegLength());
      }
      const double flexion = posture_.gait_arm_swing * arm_swing * std::clamp(drive, -1.2, 1.2);
      const double reach = march || arm_swing > 0.5 ? 0.97 - 0.3 * r + posture_.gait_arm_reach * r
                                                    : 0.97 + posture_.walk_arm_reach * r;
      ArmPose swing = ArmFromAngles(body_, side, 0.12 + body_.arm_carry_abduction, flexion + body_.arm_carry_flexion,
                                    reach - body_.arm_carry_bend);
      pose.arm[side] = BlendArm(HangingArm(body_, side), swing, std::max(r, march ? 1.0 : 0.0) *
                                                                 Envelope(f, first, end, 3));
    }
  }
}

// --- Locomotion actions ---------------------------------------------------------------------

void ClipBuilder::Locomote(const ActionSpec& spec) {
  if (spec.direction == Direction::kLeft || spec.direction == Direction::kRight) {
    LocomoteSideways(spec);
    return;
  }
  const bool run = spec.family == Family::kRun;
  const bool jog = spec.family == Family::kJog;
  const bool walk = !run && !jog;
  const double speed = spec.speed;
  // Step period from the cadence: walking ~2 steps/s, jogging and running ~2.7-2.9 steps/s.
  const double cadence = walk ? 1.55 + 0.38 * speed : (jog ? 2.55 : 2.8) * std::clamp(spec.tempo, 0.9, 1.1);
  const int period = std::max(walk ? 8 : 6, static_cast<int>(std::lround(20.0 / cadence)));
  const int double_support = walk ? std::max(1, static_cast<int>(std::lround(0.2 * period))) : 1;
  const int steps_count = std::max(walk ? 2 : 7, spec.count);
  const Side lead = spec.side;
  const double lift = walk ? 0.08 + 0.03 * spec.amplitude : (jog ? 0.12 : 0.16) * spec.amplitude;

  // Touch-downs are evenly spaced; how long each foot stays down follows the speed at that step
  // (a planted foot may travel at most `stance_length` relative to the body), so a fast step
  // leaves the ground early and a flight phase appears; walking keeps a double support.
  const int lead_in = 2;
  const int first = Append(0);
  const int ramp_steps = walk ? 2 : 3;
  const int l0 = first + lead_in;
  const int d0 = l0 + period - double_support;
  std::vector<GaitStep> steps(static_cast<size_t>(steps_count));
  for (int i = 0; i < steps_count; ++i) steps[static_cast<size_t>(i)].touchdown = d0 + i * period;
  const int last_touchdown = steps.back().touchdown;
  const int ramp_up_end = steps[static_cast<size_t>(std::min(ramp_steps, steps_count - 1))].touchdown;
  const int ramp_down_start = steps[static_cast<size_t>(std::max(0, steps_count - 1 - ramp_steps))].touchdown;
  // Provisional speed profile (no flights yet) to size the stances.
  std::vector<GaitStep> provisional = {{lead, l0, last_touchdown, 0.0, 0.0}};
  const GaitProfile unit = MakeProfile(provisional, first, last_touchdown, ramp_up_end, ramp_down_start);
  const double stance_length = 0.85 * body_.LegLength();
  std::vector<int> stance(static_cast<size_t>(steps_count));
  for (int i = 0; i < steps_count; ++i) {
    const double v = speed * unit.speed[static_cast<size_t>(steps[static_cast<size_t>(i)].touchdown - first)];
    int frames = period + double_support;
    if (!walk && v > 1e-6) frames = std::clamp(static_cast<int>(std::lround(stance_length / (v * kDt))), jog ? 5 : 4, period + 1);
    stance[static_cast<size_t>(i)] = frames;
  }
  for (int i = 0; i < steps_count; ++i) {
    GaitStep& step = steps[static_cast<size_t>(i)];
    step.side = i % 2 == 0 ? lead : Other(lead);
    const int swing = i < 2 ? period - double_support : 2 * period - stance[static_cast<size_t>(i - 2)];
    step.liftoff = step.touchdown - swing;
    step.lateral =
        SideSign(step.side) * half_width_ * (walk ? posture_.gait_width : posture_.gait_width * posture_.gait_width);
    step.lift = lift;
  }
  const int end = last_touchdown + 4;
  Append(end - first + 1);
  const GaitProfile profile = MakeProfile(steps, first, end, ramp_up_end, ramp_down_start);

  Path path;
  path.kind = Path::kStraight;
  path.start = RestPelvis();
  path.heading0 = heading_;
  path.direction = (spec.direction == Direction::kBackward ? -1.0 : 1.0) * HeadingForward(heading_);
  path.length = speed * kDt * profile.distance_frames;

  const double lean =
      (walk ? 0.04 : (jog ? 0.10 : 0.16)) * posture_.lean_scale * (spec.direction == Direction::kBackward ? -0.6 : 1.0);
  const double extension = walk ? 0.97 : (jog ? 0.95 : 0.94);
  const double desired = rest_height_ - (0.975 - extension) * body_.LegLength();
  const double arm_swing = walk ? 0.35 : (jog ? 0.6 : 0.8);
  RunGait(path, steps, profile, end, arm_swing, lean, desired, false);
}

void ClipBuilder::LocomoteSideways(const ActionSpec& spec) {
  // Step-close pattern: the leading foot steps out, the trailing foot closes; feet never cross.
  const bool walk = spec.family == Family::kWalk || spec.family == Family::kSideStep;
  const bool run = spec.family == Family::kRun;
  const bool side_step = spec.family == Family::kSideStep;
  const Side lead = spec.direction == Direction::kLeft ? kLeft : kRight;
  const int swing = side_step ? Frames(0.45 / spec.tempo) : (walk ? 7 : (run ? 4 : 5));
  const int double_support = side_step ? Frames(0.3 / spec.tempo) : (walk ? 2 : 1);
  const int pairs = std::max(1, spec.count);
  const double step_distance = side_step ? 0.30 * body_.scale * spec.amplitude
                                         : std::clamp(spec.speed * (2 * swing + 2 * double_support) * kDt, 0.15, 0.6);
  const int first = Append(0);
  std::vector<GaitStep> steps;
  int t = first + 2;
  for (int k = 0; k < pairs; ++k) {
    GaitStep lead_step{lead, t, t + swing, 0.0, side_step ? 0.08 : 0.07 + 0.02 * (run ? 1 : 0)};
    t += swing + double_support;
    GaitStep trail_step{Other(lead), t, t + swing, 0.0, lead_step.lift};
    t += swing + double_support;
    steps.push_back(lead_step);
    steps.push_back(trail_step);
  }
  const double spread = half_width_ + 0.25 * step_distance;
  for (GaitStep& step : steps) step.lateral = SideSign(step.side) * spread;
  const int end = steps.back().touchdown + 4;
  Append(end - first + 1);
  Path path;
  path.kind = Path::kStraight;
  path.start = RestPelvis();
  path.heading0 = heading_;
  path.direction = SideSign(lead) * HeadingLeft(heading_);
  path.length = step_distance * pairs;
  const int cycle = 2 * (swing + double_support);
  const GaitProfile profile = MakeProfile(steps, first, end, first + 2 + cycle / 2, steps.back().touchdown - cycle / 2);
  RunGait(path, steps, profile, end, 0.0, 0.0, rest_height_ - (run ? 0.03 : 0.01) * body_.scale, false);
  if (!walk) {
    ArmPose arms[2] = {ArmFromAngles(body_, kLeft, 0.35, 0.5, 0.7), ArmFromAngles(body_, kRight, 0.35, 0.5, 0.7)};
    BlendArms(first, end, 6, arms);
  }
}

void ClipBuilder::TurnInPlace(const ActionSpec& spec) {
  const double angle = spec.angle_deg * M_PI / 180.0;
  const double sign = spec.direction == Direction::kRight ? -1.0 : 1.0;
  const int steps_count = std::max(2, static_cast<int>(std::ceil(angle / (M_PI / 4.0))));
  const int period = Frames(0.45 / spec.tempo);
  const int double_support = std::max(2, period / 3);
  const Side lead = sign > 0 ? kLeft : kRight;
  const int first = Append(0);
  std::vector<GaitStep> steps;
  for (int i = 0; i < steps_count; ++i) {
    GaitStep step;
    step.side = i % 2 == 0 ? lead : Other(lead);
    step.touchdown = first + 2 + (period - double_support) + i * period;
    step.liftoff = step.touchdown - (period - double_support);
    step.lateral = SideSign(step.side) * half_width_;
    step.lift = 0.07;
    steps.push_back(step);
  }
  const int end = steps.back().touchdown + 4;
  Append(end - first + 1);
  Path path;
  path.kind = Path::kInPlace;
  path.start = RestPelvis();
  path.heading0 = heading_;
  path.turn_sign = sign;
  path.length = angle;
  const GaitProfile profile = MakeProfile(steps, first, end, first + 2 + period, steps.back().touchdown - period);
  RunGait(path, steps, profile, end, 0.1, 0.0, rest_height_ - 0.005, false);
}

void ClipBuilder::WalkCircle(const ActionSpec& spec) {
  const double sign = spec.direction == Direction::kRight ? -1.0 : 1.0;
  const double angle = spec.angle_deg * M_PI / 180.0;
  const double speed = spec.speed;
  const int period = std::max(8, static_cast<int>(std::lround(20.0 / (1.55 + 0.38 * speed))));
  const int double_support = std::max(1, static_cast<int>(std::lround(0.2 * period)));
  const int steps_count = std::max(6, spec.count);
  const Side lead = sign > 0 ? kRight : kLeft;  // outer foot first
  const int first = Append(0);
  std::vector<GaitStep> steps;
  for (int i = 0; i < steps_count; ++i) {
    GaitStep step;
    step.side = i % 2 == 0 ? lead : Other(lead);
    step.touchdown = first + 2 + (period - double_support) + i * period;
    step.liftoff = step.touchdown - (period - double_support);
    step.lateral = SideSign(step.side) * half_width_;
    step.lift = 0.09;
    steps.push_back(step);
  }
  const int end = steps.back().touchdown + 4;
  Append(end - first + 1);
  const int ramp_up_end = steps[2].liftoff;
  const int ramp_down_start = steps[static_cast<size_t>(steps_count - 3)].touchdown;
  const GaitProfile profile = MakeProfile(steps, first, end, ramp_up_end, ramp_down_start);
  Path path;
  path.kind = Path::kArc;
  path.start = RestPelvis();
  path.heading0 = heading_;
  path.turn_sign = sign;
  path.length = speed * kDt * profile.distance_frames;
  path.radius = std::max(0.5, path.length / angle);
  RunGait(path, steps, profile, end, 0.35, 0.03, rest_height_ - 0.005 * body_.LegLength(), false);
}

void ClipBuilder::March(const ActionSpec& spec) {
  const int period = Frames(0.55 / spec.tempo);
  const int double_support = std::max(2, period / 4);
  const int steps_count = std::max(4, spec.count);
  const int first = Append(0);
  std::vector<GaitStep> steps;
  for (int i = 0; i < steps_count; ++i) {
    GaitStep step;
    step.side = i % 2 == 0 ? spec.side : Other(spec.side);
    step.touchdown = first + 3 + (period - double_support) + i * period;
    step.liftoff = step.touchdown - (period - double_support);
    step.lateral = SideSign(step.side) * half_width_;
    step.lift = (0.18 + 0.08 * spec.amplitude) * body_.scale;
    steps.push_back(step);
  }
  const int end = steps.back().touchdown + 4;
  Append(end - first + 1);
  Path path;
  path.kind = Path::kInPlace;
  path.start = RestPelvis();
  path.heading0 = heading_;
  path.length = 0.0;
  const GaitProfile profile = MakeProfile(steps, first, end, first + period, steps.back().touchdown - period);
  RunGait(path, steps, profile, end, 0.8, 0.0, rest_height_, true);
}

void ClipBuilder::SideStep(const ActionSpec& spec) { LocomoteSideways(spec); }

// --- Whole-body actions on planted feet ------------------------------------------------------

void ClipBuilder::Squat(const ActionSpec& spec) {
  const int reps = std::max(1, spec.count);
  const double depth = std::clamp(0.30 * spec.amplitude, 0.15, 0.45) * body_.scale;
  const int down = Frames(0.8 / spec.tempo), hold = Frames(0.3 / spec.tempo), up = Frames(0.8 / spec.tempo);
  const int pause = Frames(0.25);
  const int first = Append(2 + reps * (down + hold + up + pause) + 2);
  const Vector3d center = RestPelvis();
  const Vector3d forward = HeadingForward(heading_);
  for (int f = first; f < num_frames(); ++f) {
    const int t = f - first - 2;
    const int cycle = down + hold + up + pause;
    double x = 0.0;
    if (t >= 0 && t < reps * cycle) {
      const int c = t % cycle;
      if (c < down) x = MinJerk(static_cast<double>(c) / down);
      else if (c < down + hold) x = 1.0;
      else if (c < down + hold + up) x = 1.0 - MinJerk(static_cast<double>(c - down - hold) / up);
    }
    PoseFrame& pose = frames_[f];
    pose.desired_height = rest_height_ - depth * x;
    const Vector3d pelvis = center - 0.35 * depth * x * forward;
    pose.pelvis.x() = pelvis.x();
    pose.pelvis.z() = pelvis.z();
    pose.spine_bend.x() += 1.3 * depth * x;
    for (Side side : {kLeft, kRight}) {
      pose.foot[side].knee_pole = Vector3d(SideSign(side) * 0.35, 0.0, 1.0);
      ArmPose target = spec.variant == 0 ? ArmFromAngles(body_, side, 0.1, 1.45, 0.97)
                                         : ArmPose{Vector3d(-SideSign(side) * 0.14, -0.05, 0.28) * body_.scale,
                                                   Vector3d(SideSign(side), -0.6, 0.0)};
      pose.arm[side] = BlendArm(pose.arm[side], target, spec.variant == 2 ? 0.0 : x);
    }
  }
}

void ClipBuilder::Lunge(const ActionSpec& spec) {
  const int reps = std::max(1, spec.count);
  for (int r = 0; r < reps; ++r) {
    const Side lead = spec.variant == 1 && r % 2 == 1 ? Other(spec.side) : spec.side;
    const double step_length = (0.55 + 0.15 * spec.amplitude) * body_.scale;
    const double depth = std::clamp(0.22 * spec.amplitude, 0.12, 0.32) * body_.scale;
    const int swing = Frames(0.5 / spec.tempo), down = Frames(0.6 / spec.tempo), hold = Frames(0.3),
              up = Frames(0.6 / spec.tempo);
    const int first = Append(2 + swing + down + hold + up + swing + 3);
    const Vector3d start_foot = foot_position_[lead];
    const double start_yaw = foot_yaw_[lead];
    const Vector3d forward = HeadingForward(heading_);
    const Vector3d center = RestPelvis();
    const int out_td = first + 2 + swing;
    const int back_lo = out_td + down + hold + up;
    PlantStep(lead, first + 2, out_td, start_foot + step_length * forward, start_yaw, 0.10, 0.2);
    PlantStep(lead, back_lo, back_lo + swing, start_foot, start_yaw, 0.10, 0.2);
    std::vector<PelvisKey> keys = {
        {first + 2, center, heading_, Vector3d::Zero(), 0.0},
        {out_td + down / 2, center + 0.45 * step_length * forward, heading_, Vector3d::Zero(), 0.0},
        {back_lo, center + 0.45 * step_length * forward, heading_, Vector3d::Zero(), 0.0},
        {back_lo + swing, center, heading_, Vector3d::Zero(), 0.0}};
    ApplyPelvisKeys(keys, first, num_frames() - 1);
    for (int f = first; f < num_frames(); ++f) {
      double x = 0.0;
      if (f >= out_td && f < out_td + down) x = MinJerk(static_cast<double>(f - out_td) / down);
      else if (f >= out_td + down && f < out_td + down + hold) x = 1.0;
      else if (f >= out_td + down + hold && f < back_lo) x = 1.0 - MinJerk(static_cast<double>(f - out_td - down - hold) / up);
      frames_[f].desired_height = rest_height_ - 0.02 * body_.scale - depth * x;
      frames_[f].spine_bend.x() += 0.05 * x;
    }
    if (spec.variant == 2) {
      ArmPose arms[2] = {{Vector3d(-0.10, -0.33, 0.0) * body_.scale, Vector3d(1.0, 0.0, -0.3)},
                         {Vector3d(0.10, -0.33, 0.0) * body_.scale, Vector3d(-1.0, 0.0, -0.3)}};
      BlendArms(first, num_frames() - 1, 6, arms);
    }
  }
}

void ClipBuilder::Jump(const ActionSpec& spec, double distance_m) {
  const int reps = std::max(1, spec.count);
  const Vector3d forward = HeadingForward(heading_);
  for (int r = 0; r < reps; ++r) {
    const int crouch = Frames(0.35 / spec.tempo);
    const int flight = std::clamp(static_cast<int>(std::lround((distance_m > 0 ? 8.5 : 8.0) * spec.amplitude)), 6, 11);
    const double flight_s = flight * kDt;
    const double crouch_depth = std::clamp(0.20 * spec.amplitude, 0.16, 0.28) * body_.scale;
    const double takeoff_speed_up = kGravity * flight_s / 2.0;
    // A short enough push keeps the pelvis arc below the legs' reach (cubic Hermite without overshoot).
    const int push = std::clamp(static_cast<int>(std::floor(2.6 * (crouch_depth + 0.02) / takeoff_speed_up / kDt)), 3, 6);
    const int absorb = 5;
    const int rise = Frames(0.4 / spec.tempo);
    const double push_s = push * kDt, absorb_s = absorb * kDt;
    const double speed = distance_m / (flight_s + 0.4 * push_s + 0.5 * absorb_s);
    const double lean_takeoff = speed * push_s / 2.5;
    const double lean_landing = speed * absorb_s / 2.0;

    const int first = Append(2 + crouch + push + flight + absorb + rise + 3);
    const int takeoff = first + 2 + crouch + push;
    const int landing = takeoff + flight;
    const Vector3d c0 = RestPelvis();
    const Vector3d c1 = c0 + distance_m * forward;
    const Vector3d p0 = c0 + lean_takeoff * forward;
    const Vector3d p1 = c1 - lean_landing * forward;
    std::vector<PelvisKey> keys = {{takeoff - push, c0, heading_, Vector3d::Zero(), 0.0},
                                   {takeoff, p0, heading_, speed * forward, 0.0},
                                   {landing, p1, heading_, speed * forward, 0.0},
                                   {landing + absorb, c1, heading_, Vector3d::Zero(), 0.0}};
    ApplyPelvisKeys(keys, first, num_frames() - 1);
    // Pelvis heights: crouch, (push and flight solved in Finish), absorb, rise.
    for (int f = first; f < num_frames(); ++f) {
      double x = 0.0;
      const int t = f - first - 2;
      if (t >= 0 && t < crouch) x = MinJerk(static_cast<double>(t) / crouch);
      else if (f >= first + 2 + crouch && f <= takeoff) x = 1.0;
      else if (f >= landing && f <= landing + absorb) x = 1.0;
      else if (f > landing + absorb && f <= landing + absorb + rise) x = 1.0 - MinJerk(static_cast<double>(f - landing - absorb) / rise);
      PoseFrame& pose = frames_[f];
      pose.desired_height = rest_height_ - crouch_depth * x;
      pose.spine_bend.x() += (0.35 + 0.1 * distance_m) * x;
      // Arms: back in the crouch, up (in place) or forward (jump forward) through the flight.
      double flexion = -0.7 * x;
      if (f > takeoff - push && f < landing) {
        const double u = MinJerk(static_cast<double>(f - (takeoff - push)) / (push + 2));
        flexion = -0.7 + u * ((distance_m > 0 ? 1.6 : 2.4) + 0.7);
      } else if (f >= landing && f <= landing + absorb + rise) {
        const double u = MinJerk(static_cast<double>(f - landing) / (absorb + rise));
        flexion = (1.0 - u) * (distance_m > 0 ? 1.6 : 2.4) + u * 0.0;
      }
      for (Side side : {kLeft, kRight}) pose.arm[side] = ArmFromAngles(body_, side, 0.15, flexion, 0.95);
    }
    const double tuck = (0.08 + 0.06 * spec.amplitude) * body_.scale;
    for (Side side : {kLeft, kRight}) {
      Vector3d target = foot_position_[side] + distance_m * forward;
      PlantStep(side, takeoff, landing, target, foot_yaw_[side], tuck, 0.3);
    }
    AddFlight(takeoff, landing, push, absorb);
  }
}

void ClipBuilder::JumpingJacks(const ActionSpec& spec) {
  const int jacks = std::max(2, spec.count);
  const int stance = std::clamp(static_cast<int>(std::lround(5.0 / spec.tempo)), 4, 6);
  const int flight = std::clamp(static_cast<int>(std::lround(4.0 * spec.amplitude)), 3, 5);
  const int dip = 6;
  const int hops = 2 * jacks;
  const int first = Append(2 + dip + hops * (flight + stance) + 8);
  const double wide = half_width_ + (0.16 + 0.06 * spec.amplitude) * body_.scale;
  const Vector3d center = RestPelvis();
  const Vector3d left = HeadingLeft(heading_);
  int takeoff = first + 2 + dip;
  for (int k = 0; k < hops; ++k) {
    const int landing = takeoff + flight;
    const double half = k % 2 == 0 ? wide : half_width_;
    for (Side side : {kLeft, kRight}) {
      Vector3d target = center + SideSign(side) * half * left;
      target.y() = body_.ankle_height;
      PlantStep(side, takeoff, landing, target, foot_yaw_[side], 0.06, 0.15);
    }
    AddFlight(takeoff, landing, k == 0 ? dip : stance, k == hops - 1 ? 6 : stance);
    takeoff = landing + stance;
  }
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double t = f - first - 2;
    pose.desired_height = rest_height_ - 0.05 * body_.scale * Smooth(t / dip) * Smooth((num_frames() - 3 - f) / 6.0);
    // Arms follow the feet: spread feet, arms overhead.
    const double spread = ((pose.foot[kLeft].world - pose.foot[kRight].world).dot(left) - 2 * half_width_) /
                          (2 * (wide - half_width_));
    const double abduction = 0.15 + (2.75 - 0.15) * Smooth(spread);
    for (Side side : {kLeft, kRight}) pose.arm[side] = ArmFromAngles(body_, side, abduction, 0.1, 0.96);
    pose.shrug[kLeft] = pose.shrug[kRight] = 0.2 * Smooth(spread);
  }
}

void ClipBuilder::Hop(const ActionSpec& spec) {
  const Side stance = spec.side;  // the hopping leg
  const Side held = Other(stance);
  const int hops = std::max(2, spec.count);
  const int shift = 10, lift = 6, flight = std::clamp(static_cast<int>(std::lround(4.0 * spec.amplitude)), 3, 5),
            contact = std::clamp(static_cast<int>(std::lround(5.0 / spec.tempo)), 4, 7);
  const int total = 2 + shift + lift + hops * (flight + contact) + 6 + lift + shift + 2;
  const int first = Append(total);
  const Vector3d center = RestPelvis();
  Vector3d over = foot_position_[stance];
  over = center + 0.9 * Flat(over - center);
  const int lift_off = first + 2 + shift;
  const int hops_start = lift_off + lift + 4;
  const int hops_end = hops_start + hops * (flight + contact);
  const int put_down = hops_end + 4;
  std::vector<PelvisKey> keys = {{first + 2, center, heading_, Vector3d::Zero(), 0.0},
                                 {lift_off, over, heading_, Vector3d::Zero(), 0.0},
                                 {put_down + lift, over, heading_, Vector3d::Zero(), 0.0},
                                 {put_down + lift + shift, center, heading_, Vector3d::Zero(), 0.0}};
  ApplyPelvisKeys(keys, first, num_frames() - 1);
  // The held foot: bent knee, foot behind.
  const Vector3d hip = Mirror(body_.hip_offset, held);
  const Vector3d held_relative = hip + body_.LegLength() * Vector3d(0.0, -0.62, -0.35);
  const Vector3d held_world = foot_position_[held];
  for (int f = lift_off + 1; f < put_down + lift; ++f) {
    FootPose& foot = frames_[f].foot[held];
    double w = 1.0;
    if (f < lift_off + lift) w = MinJerk(static_cast<double>(f - lift_off) / lift);
    if (f >= put_down) w = 1.0 - MinJerk(static_cast<double>(f - put_down) / lift);
    foot.world = held_world;
    foot.relative = held_relative;
    foot.relative_weight = std::max(w, 1e-3);
    foot.planted = false;
    foot.knee_pole = Vector3d(0.0, -0.3, 1.0);
  }
  int takeoff = hops_start;
  for (int k = 0; k < hops; ++k) {
    const int landing = takeoff + flight;
    PlantStep(stance, takeoff, landing, foot_position_[stance], foot_yaw_[stance], 0.02, 0.2);
    AddFlight(takeoff, landing, k == 0 ? 6 : contact, k == hops - 1 ? 6 : contact);
    takeoff = landing + contact;
  }
  ArmPose arms[2] = {ArmFromAngles(body_, kLeft, 0.7, 0.4, 0.9), ArmFromAngles(body_, kRight, 0.7, 0.4, 0.9)};
  BlendArms(first, num_frames() - 1, 8, arms);
  for (int f = first; f < num_frames(); ++f) {
    frames_[f].desired_height = rest_height_ - 0.03 * body_.scale * Envelope(f, lift_off, put_down + lift, 6);
  }
}

void ClipBuilder::Kick(const ActionSpec& spec, bool side_kick) {
  const Side kicker = spec.side;
  const Side stance = Other(kicker);
  const int kicks = std::max(1, spec.count);
  const int shift = Frames(0.4 / spec.tempo), up = Frames(0.3 / spec.tempo), extend = 3, hold = 1,
            retract = 4, down = Frames(0.3 / spec.tempo);
  const int active = up + kicks * (extend + hold + retract) + down;
  const int first = Append(2 + shift + active + shift + 2);
  const Vector3d center = RestPelvis();
  const Vector3d over = center + 0.8 * Flat(foot_position_[stance] - center);
  const int lift_off = first + 2 + shift;
  const int touchdown = lift_off + active;
  std::vector<PelvisKey> keys = {{first + 2, center, heading_, Vector3d::Zero(), 0.0},
                                 {lift_off, over, heading_, Vector3d::Zero(), 0.0},
                                 {touchdown, over, heading_, Vector3d::Zero(), 0.0},
                                 {touchdown + shift, center, heading_, Vector3d::Zero(), 0.0}};
  ApplyPelvisKeys(keys, first, num_frames() - 1);

  const double sign = SideSign(kicker);
  const double leg = body_.LegLength();
  const Vector3d hip = Mirror(body_.hip_offset, kicker);
  const double elevation = std::clamp((side_kick ? 1.05 : 1.3) * spec.amplitude, 0.7, side_kick ? 1.4 : 1.7);
  Vector3d chamber, extended, pole;
  if (side_kick) {
    chamber = hip + leg * Vector3d(sign * 0.30, -0.35, 0.30);
    extended = hip + 0.96 * leg * Vector3d(sign * std::sin(elevation), -std::cos(elevation), 0.05);
    pole = Vector3d(0.0, 0.4, 1.0);
  } else {
    chamber = hip + leg * Vector3d(0.0, -0.35, 0.42);
    extended = hip + 0.96 * leg * Vector3d(0.0, -std::cos(elevation), std::sin(elevation));
    pole = Vector3d(0.0, 1.0, 0.6);
  }
  const Vector3d plant = foot_position_[kicker];
  for (int f = lift_off + 1; f < touchdown; ++f) {
    FootPose& foot = frames_[f].foot[kicker];
    const int t = f - lift_off;
    Vector3d relative = chamber;
    double w = 1.0;
    if (t < up) {
      w = MinJerk(static_cast<double>(t) / up);
    } else if (t >= active - down) {
      w = 1.0 - MinJerk(static_cast<double>(t - (active - down)) / down);
    } else {
      const int c = (t - up) % (extend + hold + retract);
      double x;
      if (c < extend) x = MinJerk(static_cast<double>(c + 1) / extend);
      else if (c < extend + hold) x = 1.0;
      else x = 1.0 - MinJerk(static_cast<double>(c - extend - hold + 1) / retract);
      relative = chamber + x * (extended - chamber);
    }
    foot.world = plant;
    foot.relative = relative;
    foot.relative_weight = std::max(w, 1e-3);
    foot.planted = false;
    foot.knee_pole = pole;
    foot.pitch = side_kick ? 0.0 : 0.4 * w;
  }
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, lift_off - 2, touchdown + 2, 5);
    pose.desired_height = rest_height_ - 0.03 * body_.scale * Envelope(f, first + 2, touchdown + shift, shift);
    if (side_kick) {
      pose.spine_bend.z() += sign * 0.35 * w;
    } else {
      pose.spine_bend.x() += -0.15 * w;
    }
  }
  ArmPose guard[2] = {{Vector3d(-0.10, 0.05, 0.22) * body_.scale, Vector3d(0.3, -1.0, 0.0)},
                      {Vector3d(0.10, 0.05, 0.22) * body_.scale, Vector3d(-0.3, -1.0, 0.0)}};
  if (spec.variant == 1) {
    guard[kLeft] = ArmFromAngles(body_, kLeft, 1.2, 0.2, 0.95);
    guard[kRight] = ArmFromAngles(body_, kRight, 1.2, 0.2, 0.95);
  }
  BlendArms(first + 2, num_frames() - 1, 6, guard);
}

void ClipBuilder::Strikes(const ActionSpec& spec, const std::vector<int>& strikes, bool step_into_stance) {
  // Strike kinds: 0 jab (left hand by default), 1 straight punch, 2 hook, 3 uppercut; the
  // striking hand of entry i is given by `strikes[i] / 4` (0 left, 1 right).
  const int guard_in = Frames(0.35), stance_step = step_into_stance ? Frames(0.35) : 0;
  const int strike_frames = 3, retract = 4;
  std::vector<int> pauses;
  int active = 0;
  for (size_t i = 0; i < strikes.size(); ++i) {
    pauses.push_back(std::max(2, static_cast<int>(std::lround(rng_.Uniform(2.0, 6.0) / spec.tempo))));
    active += strike_frames + retract + pauses.back();
  }
  const int first = Append(2 + guard_in + stance_step + active + stance_step + guard_in + 2);
  const Vector3d forward = HeadingForward(heading_);
  const Vector3d center = RestPelvis();
  const int strikes_start = first + 2 + guard_in + stance_step;
  const int strikes_end = strikes_start + active;
  if (step_into_stance) {
    const Vector3d left_start = foot_position_[kLeft], right_start = foot_position_[kRight];
    const double ly = foot_yaw_[kLeft], ry = foot_yaw_[kRight];
    const double stagger = 0.22 * body_.scale;
    PlantStep(kLeft, first + 2 + guard_in - 2, strikes_start - 1, left_start + stagger * forward, ly + 0.15, 0.08, 0.1);
    PlantStep(kLeft, strikes_end, strikes_end + stance_step - 1, left_start, ly, 0.08, 0.1);
    std::vector<PelvisKey> keys = {{first + 2 + guard_in - 2, center, heading_, Vector3d::Zero(), 0.0},
                                   {strikes_start, center + 0.4 * stagger * forward, heading_ + 0.1, Vector3d::Zero(), 0.0},
                                   {strikes_end, center + 0.4 * stagger * forward, heading_ + 0.1, Vector3d::Zero(), 0.0},
                                   {strikes_end + stance_step, center, heading_, Vector3d::Zero(), 0.0}};
    ApplyPelvisKeys(keys, first, num_frames() - 1);
    (void)right_start;
    (void)ry;
  }
  const double s = body_.scale;
  const ArmPose guard[2] = {{Vector3d(-0.10, 0.06, 0.20) * s, Vector3d(0.3, -1.0, 0.0)},
                            {Vector3d(0.10, 0.06, 0.20) * s, Vector3d(-0.3, -1.0, 0.0)}};
  const double reach = 0.93 * body_.ArmLength() * std::clamp(spec.amplitude, 0.8, 1.05);
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, first + 2, num_frames() - 3, guard_in);
    for (Side side : {kLeft, kRight}) pose.arm[side] = BlendArm(pose.arm[side], guard[side], w);
    pose.desired_height = rest_height_ - 0.04 * s * w;
  }
  int t = strikes_start;
  for (size_t i = 0; i < strikes.size(); ++i) {
    const int kind = strikes[i] % 4;
    const Side hand = strikes[i] / 4 == 0 ? kLeft : kRight;
    const double sign = SideSign(hand);
    ArmPose target;
    Vector3d twist = Vector3d::Zero();
    double dip = 0.0;
    switch (kind) {
      case 0:  // jab: fast, straight, little rotation
        target = {Vector3d(-sign * 0.06 * s, 0.04 * s, reach), Vector3d(sign * 0.3, -1.0, 0.0)};
        twist.y() = -sign * 0.12;
        break;
      case 1:  // straight punch: the shoulder turns into it
        target = {Vector3d(-sign * 0.12 * s, 0.04 * s, reach), Vector3d(sign * 0.3, -1.0, 0.0)};
        twist.y() = -sign * 0.40 * spec.amplitude;
        break;
      case 2:  // hook: elbow up, the fist sweeps across
        target = {Vector3d(-sign * 0.25 * s, 0.05 * s, 0.30 * s), Vector3d(sign * 0.6, 0.8, -0.2)};
        twist.y() = -sign * 0.50 * spec.amplitude;
        break;
      default:  // uppercut: from low, upwards
        target = {Vector3d(-sign * 0.12 * s, 0.10 * s, 0.30 * s), Vector3d(sign * 0.2, -1.0, 0.3)};
        twist.y() = -sign * 0.30 * spec.amplitude;
        dip = 0.05 * s;
        break;
    }
    const int total = strike_frames + retract;
    for (int f = t - (kind == 3 ? 2 : 0); f < t + total && f < num_frames(); ++f) {
      const int c = f - t;
      double x;
      if (c < 0) x = 0.0;
      else if (c < strike_frames) x = MinJerk(static_cast<double>(c + 1) / strike_frames);
      else x = 1.0 - MinJerk(static_cast<double>(c - strike_frames + 1) / retract);
      PoseFrame& pose = frames_[f];
      if (kind == 3) {
        // Drop the fist first, then drive up.
        const double pre = c < 0 ? MinJerk((c + 3) / 3.0) : (c < strike_frames ? 1.0 - x : 0.0);
        ArmPose low = {Vector3d(-sign * 0.08 * s, -0.18 * s, 0.22 * s), Vector3d(sign * 0.2, -1.0, 0.0)};
        pose.arm[hand] = BlendArm(pose.arm[hand], low, 0.8 * pre);
        pose.desired_height -= dip * pre;
      }
      pose.arm[hand] = BlendArm(pose.arm[hand], target, x);
      pose.spine_bend += twist * x;
      pose.pelvis_tilt.y() += 0.4 * twist.y() * x;
    }
    t += total + pauses[i];
  }
}

void ClipBuilder::StyleWavingHand(Side side, Vector3d* hand) const {
  // Height over the shoulder scaled (below 1 twice as fast: at 0.5 the hand waves at shoulder
  // height, in front of the chest), the hand moved out sideways, then the shoulder-wrist reach
  // scaled and kept within the arm's length.
  const double sign = SideSign(side);
  const double height = hand->y();
  const double h = posture_.arm_raise_height;
  hand->y() = (h < 1.0 ? 2.0 * h - 1.0 : h) * height;
  hand->z() += (1.0 - std::min(1.0, posture_.arm_raise_height)) * 0.15 * body_.scale;
  hand->x() += sign * std::sin(posture_.arm_action_out) * std::abs(height);
  const double reach = std::min(0.995 * body_.ArmLength(), posture_.arm_action_reach * hand->norm());
  *hand = reach * hand->normalized();
}

Vector3d ClipBuilder::ElbowsIn(const Vector3d& pole) const {
  const double w = std::clamp(posture_.arm_elbows_in, 0.0, 1.0);
  return ((1.0 - w) * pole.normalized() + w * Vector3d(0.0, -1.0, 0.0)).normalized();
}

void ClipBuilder::Wave(const ActionSpec& spec) {
  const bool both = spec.family == Family::kWaveBoth || spec.both;
  const int raise = Frames(0.45 / spec.tempo), lower = Frames(0.45 / spec.tempo);
  const double period_s = 0.45 / spec.tempo;
  const int cycles = std::max(2, spec.count);
  const int waving = Frames(cycles * period_s);
  const int first = Append(2 + raise + waving + lower + 2);
  const double s = body_.scale;
  const int start = first + 2;
  const int end = start + raise + waving + lower;
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, start, end, raise);
    const double t = std::max(0, f - start - raise) * kDt;
    const double oscillation = std::sin(2.0 * M_PI * t / period_s) * Envelope(f, start + raise / 2, end - lower / 2, 3);
    for (Side side : {kLeft, kRight}) {
      if (!both && side != spec.side) continue;
      const double sign = SideSign(side);
      ArmPose target;
      if (both) {
        target.hand = Vector3d(sign * 0.12 * s + posture_.wave_sway * 0.12 * s * spec.amplitude * oscillation, 0.42 * s, 0.08 * s);
        target.pole = Vector3d(sign, 0.0, -0.3);
      } else {
        target.hand = Vector3d(sign * 0.20 * s + sign * posture_.wave_sway * 0.09 * s * spec.amplitude * oscillation, 0.30 * s, 0.12 * s);
        target.pole = Vector3d(sign, -0.5, -0.2);
      }
      if (posture_.arm_raise_height != 1.0 || posture_.arm_action_reach != 1.0 || posture_.arm_action_out != 0.0) {
        StyleWavingHand(side, &target.hand);
      }
      if (posture_.arm_elbows_in > 0.0) target.pole = ElbowsIn(target.pole);
      pose.arm[side] = BlendArm(pose.arm[side], target, w);
      pose.shrug[side] = 0.12 * w;
    }
    pose.head_turn.y() += both ? 0.0 : SideSign(spec.side) * 0.15 * w;
  }
}

void ClipBuilder::RaiseArms(const ActionSpec& spec) {
  // Variants: 0 forwards, 1 sideways, 2 overhead; `both` or one arm (spec.side).
  const int reps = std::max(1, spec.count);
  const int raise = Frames(0.7 / spec.tempo), hold = Frames(posture_.raise_hold * 0.6 / spec.tempo),
            lower = Frames(0.7 / spec.tempo);
  const int first = Append(2 + reps * (raise + hold + lower + 2) + 2);
  for (int r = 0; r < reps; ++r) {
    const int start = first + 2 + r * (raise + hold + lower + 2);
    const int end = start + raise + hold + lower;
    for (Side side : {kLeft, kRight}) {
      if (!spec.both && side != spec.side) continue;
      double abduction = 0.1, flexion = 0.0;
      if (spec.variant == 0) flexion = 1.5 * std::clamp(spec.amplitude, 0.8, 1.1);
      if (spec.variant == 1) abduction = 1.5 * std::clamp(spec.amplitude, 0.8, 1.1);
      if (spec.variant == 2) {
        abduction = 0.25;
        flexion = posture_.overhead_flexion;
      }
      if (posture_.arm_raise_height != 1.0) {  // an acted style: the arm raised less (or more) high
        flexion = std::min(3.0, flexion * posture_.arm_raise_height);
        abduction = std::min(3.0, abduction * posture_.arm_raise_height);
      }
      abduction += posture_.arm_action_out;
      ArmPose target = ArmFromAngles(body_, side, abduction, flexion, 0.97 * posture_.arm_action_reach);
      if (posture_.arm_elbows_in > 0.0) target.pole = ElbowsIn(target.pole);
      for (int f = start; f <= end; ++f) {
        const double w = Envelope(f, start, end, raise);
        frames_[f].arm[side] = BlendArm(frames_[f].arm[side], target, w);
        if (spec.variant == 2) frames_[f].shrug[side] = 0.3 * w;
      }
    }
  }
}

void ClipBuilder::Clap(const ActionSpec& spec) {
  const int claps = std::max(2, spec.count);
  const double period_s = 0.42 / spec.tempo;
  const int bring = Frames(0.4), clapping = Frames(claps * period_s);
  const int first = Append(2 + bring + clapping + bring + 2);
  const double s = body_.scale;
  const double shoulder_lateral = body_.collar.x() + body_.shoulder.x();
  const int start = first + 2, end = start + bring + clapping + bring;
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, start, end, bring);
    const double t = std::max(0, f - start - bring) * kDt;
    const double open = 0.5 - 0.5 * std::cos(2.0 * M_PI * t / period_s);  // 0 at each clap
    const double gap = 0.05 * s + 0.28 * s * spec.amplitude * open;
    for (Side side : {kLeft, kRight}) {
      const double sign = SideSign(side);
      ArmPose target{Vector3d(sign * (-shoulder_lateral + 0.5 * gap), -0.10 * s, 0.32 * s), Vector3d(sign, -0.6, -0.3)};
      pose.arm[side] = BlendArm(pose.arm[side], target, w);
    }
  }
}

void ClipBuilder::Bow(const ActionSpec& spec) {
  const int reps = std::max(1, spec.count);
  const double angle = std::clamp(0.7 * spec.amplitude, 0.35, 1.1);
  const int down = Frames(0.8 / spec.tempo), hold = Frames(0.6 / spec.tempo), up = Frames(0.8 / spec.tempo);
  const int first = Append(2 + reps * (down + hold + up + 3) + 2);
  const Vector3d center = RestPelvis();
  const Vector3d forward = HeadingForward(heading_);
  for (int f = first; f < num_frames(); ++f) {
    const int t = f - first - 2;
    const int cycle = down + hold + up + 3;
    double x = 0.0;
    if (t >= 0 && t < reps * cycle) {
      const int c = t % cycle;
      if (c < down) x = MinJerk(static_cast<double>(c) / down);
      else if (c < down + hold) x = 1.0;
      else if (c < down + hold + up) x = 1.0 - MinJerk(static_cast<double>(c - down - hold) / up);
    }
    PoseFrame& pose = frames_[f];
    pose.spine_bend.x() += angle * x;
    pose.pelvis_tilt.x() += 0.25 * angle * x;
    pose.head_turn.x() += 0.2 * x;
    const Vector3d pelvis = center - 0.10 * angle * x * forward * body_.scale;
    pose.pelvis.x() = pelvis.x();
    pose.pelvis.z() = pelvis.z();
    for (Side side : {kLeft, kRight}) {
      // Arms keep hanging under gravity (flexion undoes the trunk's pitch) or rest on the front.
      ArmPose hang = spec.variant == 0 ? ArmFromAngles(body_, side, 0.08, 1.25 * angle * x, 0.97)
                                       : ArmPose{Vector3d(-SideSign(side) * 0.10, -0.38, 0.10) * body_.scale,
                                                 Vector3d(SideSign(side), 0.0, -0.5)};
      pose.arm[side] = BlendArm(pose.arm[side], hang, spec.variant == 0 ? 1.0 : Envelope(f, first, num_frames() - 1, 6));
    }
  }
}

void ClipBuilder::Stretch(const ActionSpec& spec) {
  // Variants: 0 arms overhead and bend to each side, 1 reach up high, 2 arms out and twist.
  const int reps = std::max(1, spec.count);
  const int raise = Frames(0.7 / spec.tempo), bend = Frames(0.9 / spec.tempo), hold = Frames(0.5);
  const int first = Append(2 + raise + reps * 2 * (2 * bend + hold) + raise + 2);
  const int start = first + 2, end = num_frames() - 3;
  const double amplitude = std::clamp(spec.amplitude, 0.6, 1.3);
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, start, end, raise);
    const int t = f - start - raise;
    double side_bend = 0.0;
    if (t >= 0 && t < reps * 2 * (2 * bend + hold)) {
      const int cycle = 2 * bend + hold;
      const int c = t % cycle;
      const double sign = ((t / cycle) % 2 == 0) == (spec.side == kLeft) ? -1.0 : 1.0;  // left bend first
      double x = c < bend ? MinJerk(static_cast<double>(c) / bend) : (c < bend + hold ? 1.0 : 1.0 - MinJerk(static_cast<double>(c - bend - hold) / bend));
      side_bend = sign * x;
    }
    for (Side side : {kLeft, kRight}) {
      ArmPose target;
      if (spec.variant == 2) target = ArmFromAngles(body_, side, 1.5, 0.0, 0.98);
      else target = ArmFromAngles(body_, side, 0.2, 2.95, 0.99);
      pose.arm[side] = BlendArm(pose.arm[side], target, w);
      if (spec.variant != 2) pose.shrug[side] = 0.3 * w;
    }
    if (spec.variant == 0) pose.spine_bend.z() += 0.45 * amplitude * side_bend;
    if (spec.variant == 1) pose.spine_bend.x() += -0.12 * w;
    if (spec.variant == 2) pose.spine_bend.y() += 0.6 * amplitude * side_bend;
  }
}

void ClipBuilder::Balance(const ActionSpec& spec) {
  const Side held = spec.side;
  const Side stance = Other(held);
  const int shift = Frames(0.5), lift = Frames(0.5 / spec.tempo);
  const int hold = Frames(std::clamp(2.0 * spec.amplitude, 1.2, 4.0));
  const int first = Append(2 + shift + lift + hold + lift + shift + 2);
  const Vector3d center = RestPelvis();
  const Vector3d over = center + 0.9 * Flat(foot_position_[stance] - center);
  const int lift_off = first + 2 + shift;
  const int put_down = lift_off + lift + hold;
  std::vector<PelvisKey> keys = {{first + 2, center, heading_, Vector3d::Zero(), 0.0},
                                 {lift_off, over, heading_, Vector3d::Zero(), 0.0},
                                 {put_down + lift, over, heading_, Vector3d::Zero(), 0.0},
                                 {put_down + lift + shift, center, heading_, Vector3d::Zero(), 0.0}};
  ApplyPelvisKeys(keys, first, num_frames() - 1);
  const Vector3d hip = Mirror(body_.hip_offset, held);
  const double leg = body_.LegLength();
  const Vector3d relative = spec.variant == 0 ? hip + leg * Vector3d(0.0, -0.45, 0.40)   // knee up in front
                                              : hip + leg * Vector3d(0.0, -0.55, -0.65);  // leg back
  const Vector3d plant = foot_position_[held];
  for (int f = lift_off + 1; f < put_down + lift; ++f) {
    FootPose& foot = frames_[f].foot[held];
    double w = 1.0;
    if (f < lift_off + lift) w = MinJerk(static_cast<double>(f - lift_off) / lift);
    if (f >= put_down) w = 1.0 - MinJerk(static_cast<double>(f - put_down) / lift);
    foot.world = plant;
    foot.relative = relative;
    foot.relative_weight = std::max(w, 1e-3);
    foot.planted = false;
    foot.pitch = 0.3 * w;
  }
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, lift_off - 3, put_down + lift + 3, lift);
    const double wobble = std::sin(2.0 * M_PI * 0.7 * (f - first) * kDt);
    if (spec.variant == 1) pose.spine_bend.x() += 0.5 * w;
    pose.spine_bend.z() += 0.03 * wobble * w;
    for (Side side : {kLeft, kRight}) {
      ArmPose out = ArmFromAngles(body_, side, 1.35 + 0.08 * wobble * SideSign(side), 0.15, 0.96);
      pose.arm[side] = BlendArm(pose.arm[side], out, w);
    }
    pose.desired_height = rest_height_ - 0.02 * body_.scale * w;
  }
}

void ClipBuilder::Dance(const ActionSpec& spec) {
  // Variant 0: step-touch side to side with swinging arms; variant 1: a twist on the spot.
  const int beats = std::max(4, spec.count);
  const int beat = std::clamp(static_cast<int>(std::lround(10.0 / spec.tempo)), 7, 13);
  const int first = Append(3 + beats * beat + 6);
  const double s = body_.scale;
  const Vector3d left = HeadingLeft(heading_);
  const int start = first + 3;
  if (spec.variant == 0) {
    const double step = 0.28 * s * spec.amplitude;
    Side mover = spec.side;
    std::vector<PelvisKey> keys = {{start, RestPelvis(), heading_, Vector3d::Zero(), 0.0}};
    for (int b = 0; b < beats; ++b) {
      const int lo = start + b * beat;
      const int td = lo + beat - 3;
      const bool out = b % 2 == 0;
      const Side foot = out ? mover : Other(mover);
      Vector3d target = foot_position_[foot];
      const Vector3d other = foot_position_[Other(foot)];
      if (out) {
        target = foot_position_[foot] + SideSign(foot) * step * left;
      } else {
        // Close next to the other foot.
        target = other + SideSign(foot) * 2.0 * half_width_ * left;
      }
      target.y() = body_.ankle_height;
      PlantStep(foot, lo, td, target, foot_yaw_[foot], 0.07, 0.2);
      keys.push_back({td, 0.5 * (foot_position_[kLeft] + foot_position_[kRight]), heading_, Vector3d::Zero(), 0.0});
      if (!out) mover = Other(mover);
    }
    // The last beat may leave the feet apart: close them.
    const Vector3d mid = 0.5 * (foot_position_[kLeft] + foot_position_[kRight]);
    for (Side side : {kLeft, kRight}) {
      Vector3d rest = mid + SideSign(side) * half_width_ * left;
      rest.y() = body_.ankle_height;
      if ((rest - foot_position_[side]).norm() > 1e-6) {
        const int lo = start + beats * beat;
        Append(beat);
        PlantStep(side, lo, lo + beat - 3, rest, heading_ + SideSign(side) * kToeOut, 0.04, 0.1);
        keys.push_back({lo + beat - 3, mid, heading_, Vector3d::Zero(), 0.0});
      }
    }
    for (size_t k = 1; k + 1 < keys.size(); ++k) {
      keys[k].velocity = (keys[k + 1].position - keys[k - 1].position) / ((keys[k + 1].frame - keys[k - 1].frame) * kDt);
    }
    ApplyPelvisKeys(keys, first, num_frames() - 1);
  }
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, start, num_frames() - 3, 6);
    const double phase = 2.0 * M_PI * (f - start) / (2.0 * beat);
    pose.desired_height = rest_height_ - (0.02 + 0.02 * (0.5 - 0.5 * std::cos(2.0 * phase))) * s * w;
    if (spec.variant == 1) {
      pose.pelvis_tilt.y() += 0.3 * spec.amplitude * std::sin(phase) * w;
      pose.spine_bend.y() += -0.45 * spec.amplitude * std::sin(phase) * w;
    }
    for (Side side : {kLeft, kRight}) {
      const double sign = SideSign(side);
      ArmPose target{Vector3d(sign * 0.10 * s + 0.12 * s * std::sin(phase), -0.05 * s + 0.05 * s * std::cos(2 * phase),
                              0.22 * s),
                     Vector3d(sign, -1.0, -0.2)};
      pose.arm[side] = BlendArm(pose.arm[side], target, w);
    }
    pose.head_turn.z() += 0.08 * std::sin(phase) * w;
  }
}

void ClipBuilder::ArmCircles(const ActionSpec& spec) {
  const int circles = std::max(2, spec.count);
  const double period_s = 0.6 / spec.tempo;
  const int raise = Frames(0.6), circling = Frames(circles * period_s);
  const int first = Append(2 + raise + circling + raise + 2);
  const int start = first + 2, end = start + raise + circling + raise;
  const double direction = spec.variant == 0 ? 1.0 : -1.0;
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, start, end, raise);
    const double phase = direction * 2.0 * M_PI * std::max(0, f - start - raise) * kDt / period_s;
    const double radius = 0.25 * spec.amplitude * Envelope(f, start + raise / 2, end - raise / 2, 4);
    for (Side side : {kLeft, kRight}) {
      const ArmPose target = ArmFromAngles(body_, side, 1.5 + radius * std::cos(phase), radius * std::sin(phase), 0.98);
      pose.arm[side] = BlendArm(pose.arm[side], target, w);
    }
  }
}

void ClipBuilder::ToeTouch(const ActionSpec& spec) {
  const int reps = std::max(1, spec.count);
  const double angle = std::clamp(1.35 * spec.amplitude, 1.0, 1.5);
  const int down = Frames(1.0 / spec.tempo), hold = Frames(0.5), up = Frames(1.0 / spec.tempo);
  const int first = Append(2 + reps * (down + hold + up + 2) + 2);
  const Vector3d center = RestPelvis();
  const Vector3d forward = HeadingForward(heading_);
  for (int f = first; f < num_frames(); ++f) {
    const int t = f - first - 2;
    const int cycle = down + hold + up + 2;
    double x = 0.0;
    if (t >= 0 && t < reps * cycle) {
      const int c = t % cycle;
      if (c < down) x = MinJerk(static_cast<double>(c) / down);
      else if (c < down + hold) x = 1.0;
      else if (c < down + hold + up) x = 1.0 - MinJerk(static_cast<double>(c - down - hold) / up);
    }
    PoseFrame& pose = frames_[f];
    pose.spine_bend.x() += 0.6 * angle * x;
    pose.pelvis_tilt.x() += 0.4 * angle * x;
    const Vector3d pelvis = center - 0.15 * x * forward * body_.scale;
    pose.pelvis.x() = pelvis.x();
    pose.pelvis.z() = pelvis.z();
    for (Side side : {kLeft, kRight}) pose.arm[side] = ArmFromAngles(body_, side, 0.05, angle * x, 0.99);
  }
}

void ClipBuilder::LookAround(const ActionSpec& spec) {
  const int reps = std::max(1, spec.count);
  const int turn = Frames(0.7 / spec.tempo), hold = Frames(0.5);
  const int first = Append(2 + reps * 2 * (2 * turn + hold) + 2);
  const double amplitude = std::clamp(0.8 * spec.amplitude, 0.5, 1.1);
  for (int f = first; f < num_frames(); ++f) {
    const int t = f - first - 2;
    const int cycle = 2 * turn + hold;
    double x = 0.0;
    if (t >= 0 && t < reps * 2 * cycle) {
      const int c = t % cycle;
      const double sign = ((t / cycle) % 2 == 0) == (spec.side == kLeft) ? 1.0 : -1.0;
      x = sign * (c < turn ? MinJerk(static_cast<double>(c) / turn) : (c < turn + hold ? 1.0 : 1.0 - MinJerk(static_cast<double>(c - turn - hold) / turn)));
    }
    PoseFrame& pose = frames_[f];
    pose.head_turn.y() += amplitude * x;
    pose.spine_bend.y() += 0.3 * amplitude * x;
    if (spec.variant == 1) {  // shading the eyes with one hand
      const Side hand = spec.side;
      ArmPose shade{Vector3d(-SideSign(hand) * 0.12, 0.30, 0.18) * body_.scale, Vector3d(SideSign(hand), 0.0, -0.2)};
      pose.arm[hand] = BlendArm(pose.arm[hand], shade, Envelope(f, first + 2, num_frames() - 3, 8));
    }
  }
}

// --- Flagged (non-grounded or object-interaction) actions -------------------------------------

void ClipBuilder::Swim(const ActionSpec& spec) {
  // Prone in the air (there is no water): body horizontal at `height`, arms stroking, legs kicking.
  const int frames = Frames(std::clamp(3.0 + 2.0 * spec.amplitude, 3.0, 8.0));
  const int first = Append(frames);
  const double height = 0.75 * body_.scale;
  const double speed = 0.6 * spec.tempo;
  const Vector3d forward = HeadingForward(heading_);
  const Vector3d start = RestPelvis();
  const double period_s = 1.2 / spec.tempo;
  const double leg = body_.LegLength();
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double t = (f - first) * kDt;
    const Vector3d position = start + speed * t * forward;
    pose.pelvis = Vector3d(position.x(), height, position.z());
    pose.desired_height = height;
    pose.pelvis_tilt = Vector3d(1.45, 0.0, 0.0);
    pose.spine_bend = Vector3d(-0.15, 0.0, 0.0);
    pose.head_turn = Vector3d(-0.6, 0.0, 0.0);
    const double phase = 2.0 * M_PI * t / period_s;
    const Eigen::Matrix3d tilt = RotationFromVector(pose.pelvis_tilt);
    for (Side side : {kLeft, kRight}) {
      const double sign = SideSign(side);
      // Legs straight back with a flutter (crawl) or a frog kick (breaststroke).
      const double kick = spec.variant == 0 ? 0.12 * std::sin(3.0 * phase + (side == kLeft ? 0.0 : M_PI))
                                            : 0.10 * std::sin(phase);
      const Vector3d hip = Mirror(body_.hip_offset, side);
      Vector3d relative = tilt * (hip + Vector3d(0.0, -0.97 * leg, kick));
      pose.foot[side].relative = relative;
      pose.foot[side].relative_weight = 1.0;
      pose.foot[side].planted = false;
      pose.foot[side].pitch = 1.2;
      pose.foot[side].world = pose.pelvis;
      double arm_phase = spec.variant == 0 ? phase + (side == kLeft ? 0.0 : M_PI) : phase;
      const double reach = 0.95;
      ArmPose arm;
      if (spec.variant == 0) {
        arm = ArmFromAngles(body_, side, 0.25, M_PI / 2.0 + 1.5 * std::cos(arm_phase), reach);
      } else {
        arm = ArmFromAngles(body_, side, 0.4 + 0.6 * (0.5 + 0.5 * std::sin(arm_phase)), 1.6 + 0.5 * std::cos(arm_phase), 0.8);
      }
      (void)sign;
      pose.arm[side] = arm;
    }
  }
}

void ClipBuilder::Violin(const ActionSpec& spec) {
  const int strokes = std::max(2, spec.count);
  const double stroke_s = 0.8 / spec.tempo;
  const int raise = Frames(0.7), playing = Frames(strokes * stroke_s);
  const int first = Append(2 + raise + playing + raise + 2);
  const int start = first + 2, end = start + raise + playing + raise;
  const double s = body_.scale;
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double w = Envelope(f, start, end, raise);
    const double t = std::max(0, f - start - raise) * kDt;
    const double bow = 0.5 - 0.5 * std::cos(M_PI * t / stroke_s);  // 0 -> 1 -> 0 across strokes
    // Left hand holds the neck out in front; the right hand draws the bow across the body.
    ArmPose hold{Vector3d(-0.05, 0.06, 0.42) * s, Vector3d(-0.3, -1.0, 0.0)};
    ArmPose draw{Vector3d(0.05 + 0.30 * bow * spec.amplitude, 0.05 + 0.05 * bow, 0.28) * s, Vector3d(-0.6, -0.6, -0.3)};
    pose.arm[kLeft] = BlendArm(pose.arm[kLeft], hold, w);
    pose.arm[kRight] = BlendArm(pose.arm[kRight], draw, w);
    pose.head_turn += Vector3d(0.15, 0.35, -0.3) * w;
    pose.spine_bend.z() += 0.04 * std::sin(2.0 * M_PI * t / (2 * stroke_s)) * w;
  }
}

void ClipBuilder::CarryBox(const ActionSpec& spec) {
  const int before = num_frames();
  ActionSpec walk = spec;
  walk.family = Family::kWalk;
  walk.direction = Direction::kForward;
  Locomote(walk);
  const double s = body_.scale;
  const double shoulder_lateral = body_.collar.x() + body_.shoulder.x();
  const double box_half = 0.18 * s * std::clamp(spec.amplitude, 0.8, 1.2);
  for (int f = before; f < num_frames(); ++f) {
    for (Side side : {kLeft, kRight}) {
      const double sign = SideSign(side);
      frames_[f].arm[side] = {Vector3d(sign * (box_half - shoulder_lateral), -0.24 * s, 0.33 * s), Vector3d(sign, -0.7, -0.2)};
    }
    frames_[f].spine_bend.x() += -0.05;
  }
}

void ClipBuilder::ClimbLadder(const ActionSpec& spec) {
  // A ladder in front (rungs every 0.3 m); the feet plant on rungs, so the clip leaves the floor.
  const int rungs = std::clamp(spec.count, 2, 5);
  const double rung_spacing = 0.30;
  const int swing = Frames(0.6 / spec.tempo), settle = Frames(0.25);
  const int first = Append(2 + 2 * rungs * (swing + settle) + 6);
  const Vector3d forward = HeadingForward(heading_);
  const double foot_ahead = 0.30 * body_.scale;
  int t = first + 2;
  Side foot = spec.side;
  std::vector<PelvisKey> keys = {{t, RestPelvis(), heading_, Vector3d::Zero(), 0.0}};
  for (int k = 1; k <= 2 * rungs; ++k) {
    const int rung = (k + 1) / 2;
    Vector3d target = Flat(foot_position_[foot]);
    if (k <= 2) target += foot_ahead * forward;
    target.y() = rung * rung_spacing + body_.ankle_height;
    PlantStep(foot, t, t + swing, target, foot_yaw_[foot], 0.10, 0.2);
    t += swing + settle;
    Vector3d pelvis = 0.5 * (foot_position_[kLeft] + foot_position_[kRight]) - 0.05 * forward;
    keys.push_back({t, pelvis, heading_, Vector3d::Zero(), 0.0});
    foot = Other(foot);
  }
  ApplyPelvisKeys(keys, first, num_frames() - 1);
  const double s = body_.scale;
  for (int f = first; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double support = 0.5 * (pose.foot[kLeft].world.y() + pose.foot[kRight].world.y()) - body_.ankle_height;
    pose.desired_height = rest_height_ + support - 0.05 * s;
    const double phase = 2.0 * M_PI * (f - first) * kDt / (2.0 * (swing + settle) * kDt);
    for (Side side : {kLeft, kRight}) {
      const double reach_up = 0.5 + 0.5 * std::sin(phase + (side == kLeft ? 0.0 : M_PI));
      ArmPose grip{Vector3d(SideSign(side) * 0.02, (0.10 + 0.25 * reach_up) * s, 0.30 * s), Vector3d(SideSign(side), -1.0, 0.0)};
      pose.arm[side] = BlendArm(pose.arm[side], grip, Envelope(f, first, num_frames() + 20, 8));
    }
  }
}

// --- Dispatch -------------------------------------------------------------------------------

void ClipBuilder::Perform(const ActionSpec& spec) {
  switch (spec.family) {
    case Family::kWalk:
    case Family::kJog:
    case Family::kRun: Locomote(spec); break;
    case Family::kSideStep: SideStep(spec); break;
    case Family::kTurn: TurnInPlace(spec); break;
    case Family::kWalkCircle: WalkCircle(spec); break;
    case Family::kMarch: March(spec); break;
    case Family::kSquat: Squat(spec); break;
    case Family::kLunge: Lunge(spec); break;
    case Family::kJumpInPlace: Jump(spec, 0.0); break;
    case Family::kJumpForward: Jump(spec, std::clamp(0.7 * spec.amplitude, 0.4, 1.1) * body_.scale); break;
    case Family::kJumpingJacks: JumpingJacks(spec); break;
    case Family::kHop: Hop(spec); break;
    case Family::kFrontKick: Kick(spec, false); break;
    case Family::kSideKick: Kick(spec, true); break;
    case Family::kJab: {
      std::vector<int> strikes(static_cast<size_t>(std::max(1, spec.count)), spec.side == kLeft ? 0 : 4);
      Strikes(spec, strikes, spec.variant == 1);
      break;
    }
    case Family::kPunch: {
      std::vector<int> strikes;
      for (int i = 0; i < std::max(1, spec.count); ++i) {
        const bool alternate = spec.both && i % 2 == 1;
        strikes.push_back(1 + 4 * ((spec.side == kRight) != alternate ? 1 : 0));
      }
      Strikes(spec, strikes, false);
      break;
    }
    case Family::kUppercut: {
      std::vector<int> strikes(static_cast<size_t>(std::max(1, spec.count)), 3 + (spec.side == kRight ? 4 : 0));
      Strikes(spec, strikes, false);
      break;
    }
    case Family::kBoxingCombo: {
      // jab, cross, then hooks and uppercuts from alternating hands.
      std::vector<int> strikes = {0, 5};
      const int extra = std::max(1, spec.count - 2);
      for (int i = 0; i < extra; ++i) strikes.push_back((i % 2 == 0 ? 2 : 3) + 4 * (i % 2));
      Strikes(spec, strikes, true);
      break;
    }
    case Family::kWave:
    case Family::kWaveBoth: Wave(spec); break;
    case Family::kRaiseArms: RaiseArms(spec); break;
    case Family::kClap: Clap(spec); break;
    case Family::kBow: Bow(spec); break;
    case Family::kStretch: Stretch(spec); break;
    case Family::kBalance: Balance(spec); break;
    case Family::kDance: Dance(spec); break;
    case Family::kArmCircles: ArmCircles(spec); break;
    case Family::kToeTouch: ToeTouch(spec); break;
    case Family::kLookAround: LookAround(spec); break;
    case Family::kSwim: Swim(spec); break;
    case Family::kViolin: Violin(spec); break;
    case Family::kCarryBox: CarryBox(spec); break;
    case Family::kClimbLadder: ClimbLadder(spec); break;
    case Family::kCount: throw std::logic_error("ClipBuilder: no such family");
  }
}

// --- Finishing: pelvis heights, swing feet, joints --------------------------------------------

void ClipBuilder::AddUpperBodySway(double liveliness) {
  // Each channel a sum of two sinusoids of random frequency and phase.
  auto channel = [&](double amplitude) {
    struct Wave {
      double amplitude, omega, phase;
    };
    std::array<Wave, 2> waves;
    for (Wave& w : waves) w = {amplitude * rng_.Uniform(0.3, 1.0), 2.0 * M_PI * rng_.Uniform(0.2, 1.5), rng_.Uniform(0.0, 2.0 * M_PI)};
    return [waves](double t) { return waves[0].amplitude * std::sin(waves[0].omega * t + waves[0].phase) +
                                      waves[1].amplitude * std::sin(waves[1].omega * t + waves[1].phase); };
  };
  const double a = liveliness;
  const auto spine_pitch = channel(0.04 * a), spine_twist = channel(0.05 * a), spine_roll = channel(0.03 * a);
  const auto head_pitch = channel(0.06 * a), head_yaw = channel(0.10 * a), head_roll = channel(0.04 * a);
  std::array<std::array<std::function<double(double)>, 3>, 2> hand;
  for (auto& side : hand)
    for (auto& axis : side) axis = channel(0.025 * a * body_.scale);
  for (int f = 0; f < num_frames(); ++f) {
    PoseFrame& pose = frames_[f];
    const double t = f * kDt;
    pose.spine_bend += Vector3d(spine_pitch(t), spine_twist(t), spine_roll(t));
    pose.head_turn += Vector3d(head_pitch(t), head_yaw(t), head_roll(t));
    for (Side side : {kLeft, kRight}) {
      Vector3d& target = pose.arm[side].hand;
      target += Vector3d(hand[side][0](t), hand[side][1](t), hand[side][2](t));
      const double reach = 0.999 * body_.ArmLength();
      if (target.norm() > reach) target *= reach / target.norm();
    }
  }
}

ClipResult ClipBuilder::Finish(double liveliness) {
  ClipResult result;
  const int n = num_frames();
  std::vector<double> limit(static_cast<size_t>(n)), base(static_cast<size_t>(n)), height(static_cast<size_t>(n));
  std::vector<char> constrained(static_cast<size_t>(n), 0), in_flight(static_cast<size_t>(n), 0);
  if (posture_.pelvis_forward != 0.0) {
    for (PoseFrame& pose : frames_) pose.pelvis += posture_.pelvis_forward * HeadingForward(pose.heading);
  }
  for (int f = 0; f < n; ++f) {
    bool any = false;
    limit[f] = ReachLimit(body_, frames_[f], kStanceExtension, &any);
    constrained[f] = any;
    base[f] = any ? SoftMin(frames_[f].desired_height, limit[f] - 0.002, 0.01) : frames_[f].desired_height;
  }
  height = base;
  auto base_slope = [&](int f) {
    const int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
    return b > a ? (base[b] - base[a]) / ((b - a) * kDt) : 0.0;
  };
  auto fill_hermite = [&](int a, double ya, double va, int b, double yb, double vb) {
    const double duration = (b - a) * kDt;
    for (int f = a; f <= b; ++f) height[f] = Hermite(ya, va, yb, vb, duration, (f - a) * kDt);
  };

  std::sort(flights_.begin(), flights_.end(), [](const Flight& a, const Flight& b) { return a.takeoff < b.takeoff; });
  const int flights = static_cast<int>(flights_.size());
  struct Arc {
    double y_takeoff = 0, v_takeoff = 0, y_landing = 0, v_landing = 0;
    int push_start = 0, absorb_end = 0;  // stance frames shaped by the take-off and the landing
    double y_push = 0, y_absorb = 0;     // pelvis height (at rest vertically) where they begin / end
  };
  std::vector<Arc> arcs(static_cast<size_t>(flights));
  for (int k = 0; k < flights; ++k) {
    const Flight& flight = flights_[k];
    Arc& arc = arcs[k];
    const double duration = (flight.landing - flight.takeoff) * kDt;
    // Legs nearly straight at take-off and touch-down.
    arc.y_takeoff = limit[flight.takeoff] - 0.003;
    arc.y_landing = limit[flight.landing] - 0.003;
    arc.v_takeoff = (arc.y_landing - arc.y_takeoff) / duration + 0.5 * kGravity * duration;
    arc.v_landing = arc.v_takeoff - kGravity * duration;
    for (int f = flight.takeoff; f <= flight.landing; ++f) {
      const double t = (f - flight.takeoff) * kDt;
      height[f] = arc.y_takeoff + arc.v_takeoff * t - 0.5 * kGravity * t * t;
      if (f > flight.takeoff && f < flight.landing) in_flight[f] = 1;
    }
    // Push: from a crouch at rest to (take-off height, take-off speed). A cubic Hermite with end
    // slope v over T rises monotonically when v T <= 3 (rise); 2.6 keeps a margin. The crouch is
    // the action's own (base) or deeper when the push needs it.
    auto stance_arc = [&](int edge, int frames_allowed, double y_edge, double speed, int direction, int* other_end,
                          double* y_other) {
      int frames_used = std::max(1, frames_allowed);
      const int candidate = std::clamp(edge - direction * frames_used, 0, n - 1);
      const double rise = y_edge - base[candidate];
      if (rise > 0.0) {
        const int needed = static_cast<int>(std::floor(2.6 * rise / std::abs(speed) / kDt));
        frames_used = std::clamp(needed, std::min(3, frames_used), frames_used);
      } else {
        frames_used = std::min(3, frames_used);
      }
      *other_end = std::clamp(edge - direction * frames_used, 0, n - 1);
      const double seconds = std::abs(edge - *other_end) * kDt;
      *y_other = std::min(base[*other_end], y_edge - std::abs(speed) * seconds / 2.6);
    };
    stance_arc(flight.takeoff, flight.push, arc.y_takeoff, arc.v_takeoff, +1, &arc.push_start, &arc.y_push);
    stance_arc(flight.landing, flight.absorb, arc.y_landing, arc.v_landing, -1, &arc.absorb_end, &arc.y_absorb);
  }
  constexpr int kRecovery = 6;  // frames to blend a crouch back into the action's own heights
  for (int k = 0; k < flights; ++k) {
    const Flight& flight = flights_[k];
    const Arc& arc = arcs[k];
    const bool joined_before =
        k > 0 && flights_[k - 1].landing + flights_[k - 1].absorb >= flight.takeoff - flight.push;
    if (joined_before) {
      fill_hermite(flights_[k - 1].landing, arcs[k - 1].y_landing, arcs[k - 1].v_landing, flight.takeoff,
                   arc.y_takeoff, arc.v_takeoff);
      continue;
    }
    fill_hermite(arc.push_start, arc.y_push, 0.0, flight.takeoff, arc.y_takeoff, arc.v_takeoff);
    const int previous_end = k > 0 ? arcs[k - 1].absorb_end : -1;
    if (previous_end >= 0 && arc.push_start - previous_end <= 2 * kRecovery) {
      fill_hermite(previous_end, arcs[k - 1].y_absorb, 0.0, arc.push_start, arc.y_push, 0.0);
    } else {
      const int prep = std::max(previous_end + 1, arc.push_start - kRecovery);
      if (prep >= 0 && prep < arc.push_start) fill_hermite(prep, base[prep], base_slope(prep), arc.push_start, arc.y_push, 0.0);
      if (previous_end >= 0) {
        const int recovered = std::min(n - 1, previous_end + kRecovery);
        fill_hermite(previous_end, arcs[k - 1].y_absorb, 0.0, recovered, base[recovered], base_slope(recovered));
      }
    }
  }
  for (int k = 0; k < flights; ++k) {
    const bool joined_after = k + 1 < flights && flights_[k].landing + flights_[k].absorb >=
                                                     flights_[k + 1].takeoff - flights_[k + 1].push;
    if (joined_after) continue;
    fill_hermite(flights_[k].landing, arcs[k].y_landing, arcs[k].v_landing, arcs[k].absorb_end, arcs[k].y_absorb, 0.0);
    if (k + 1 == flights) {
      const int recovered = std::min(n - 1, arcs[k].absorb_end + kRecovery);
      if (recovered > arcs[k].absorb_end) {
        fill_hermite(arcs[k].absorb_end, arcs[k].y_absorb, 0.0, recovered, base[recovered], base_slope(recovered));
      }
    }
  }
  // A planted foot must stay reachable: where an arc would lift the pelvis too high, lower it.
  for (int f = 0; f < n; ++f) {
    if (in_flight[f] || !constrained[f]) continue;
    if (height[f] > limit[f] - 1e-4) {
      height[f] = limit[f] - 1e-4;
      ++result.stance_height_clamps;
    }
  }
  for (int f = 0; f < n; ++f) frames_[f].pelvis.y() = height[f];

  // Swing feet: within reach of the hip, above the floor, toes not below the floor.
  const double swing_reach = kSwingExtension * body_.LegLength();
  for (int f = 0; f < n; ++f) {
    PoseFrame& pose = frames_[f];
    for (Side side : {kLeft, kRight}) {
      FootPose& foot = pose.foot[side];
      if (foot.planted) continue;
      Vector3d ankle = AnklePosition(pose, side);
      const Vector3d hip = HipPosition(body_, pose, side);
      Vector3d offset = ankle - hip;
      if (offset.norm() > swing_reach) {
        Vector3d horizontal = Flat(offset);
        if (horizontal.norm() > 0.98 * swing_reach) horizontal *= 0.98 * swing_reach / horizontal.norm();
        const double drop = std::sqrt(swing_reach * swing_reach - horizontal.squaredNorm());
        offset = horizontal + Vector3d(0.0, offset.y() < 0 ? -drop : drop, 0.0);
        if (offset.y() < 0 && ankle.y() > hip.y() - drop) offset.y() = ankle.y() - hip.y();
        ankle = hip + offset;
      }
      ankle.y() = std::max(ankle.y(), body_.ankle_height);
      foot.world = ankle;
      foot.relative_weight = 0.0;
      // No toe pitch while the foot is near the ground (lift-off and set-down stay vertical, so
      // the ball of the foot does not slide), full pitch from 5 cm of clearance.
      foot.pitch *= Smooth((ankle.y() - body_.ankle_height - 0.01 * body_.scale) / (0.04 * body_.scale));
      // Toe down only as far as keeps the ball of the foot above the floor.
      auto toe_height = [&](double pitch) {
        return ankle.y() + (PitchRotation(pitch) * body_.foot_vector).y();
      };
      if (foot.pitch > 0.0 && toe_height(foot.pitch) < body_.ToeHeight()) {
        double lo = 0.0, hi = foot.pitch;
        for (int i = 0; i < 30; ++i) {
          const double mid = 0.5 * (lo + hi);
          (toe_height(mid) < body_.ToeHeight() ? hi : lo) = mid;
        }
        foot.pitch = lo;
      }
    }
  }

  if (liveliness > 0.0) AddUpperBodySway(liveliness);
  result.joints.resize(n, 3 * kNumJoints);
  for (int f = 0; f < n; ++f) result.joints.row(f) = PoseToJoints(body_, frames_[f], &result.diagnostics);
  result.poses = std::move(frames_);  // the builder is finished with them
  frames_.clear();
  result.flights = flights_;
  return result;
}

}  // namespace rfb::motion::corpus
