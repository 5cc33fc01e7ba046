#include "methods/motion/corpus.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "methods/motion/bvh_import.h"
#include "methods/motion/corpus_captions.h"
#include "sim/util/atomic_file.h"

namespace rfb::motion {
namespace {

using corpus::ActionSpec;
using corpus::Direction;
using corpus::Family;
using corpus::Rng;

constexpr int kMinFrames = 40;   // 2 s
constexpr int kMaxFrames = 200;  // 10 s

corpus::Side RandomSide(Rng& rng) { return rng.Chance(0.5) ? corpus::kLeft : corpus::kRight; }

Direction LocomotionDirection(Rng& rng, double forward, double backward) {
  const double u = rng.Uniform();
  if (u < forward) return Direction::kForward;
  if (u < forward + backward) return Direction::kBackward;
  return rng.Chance(0.5) ? Direction::kLeft : Direction::kRight;
}

// Parameters of one action of a family, drawn from ranges that stay physically sensible.
ActionSpec SampleAction(Family family, Rng& rng) {
  ActionSpec a;
  a.family = family;
  a.side = RandomSide(rng);
  a.direction = rng.Chance(0.5) ? Direction::kLeft : Direction::kRight;
  a.tempo = rng.Uniform(0.8, 1.25);
  a.amplitude = rng.Uniform(0.75, 1.3);
  a.count = 1;
  switch (family) {
    case Family::kWalk:
      a.direction = LocomotionDirection(rng, 0.55, 0.2);
      if (a.direction == Direction::kForward) a.speed = rng.Uniform(0.8, 1.6);
      else if (a.direction == Direction::kBackward) a.speed = rng.Uniform(0.6, 1.0);
      else a.speed = rng.Uniform(0.3, 0.5);
      a.count = a.direction == Direction::kForward || a.direction == Direction::kBackward ? rng.Int(4, 12) : rng.Int(2, 5);
      break;
    case Family::kJog:
      a.direction = LocomotionDirection(rng, 0.6, 0.2);
      if (a.direction == Direction::kForward) a.speed = rng.Uniform(2.0, 2.8);
      else if (a.direction == Direction::kBackward) a.speed = rng.Uniform(1.5, 2.2);
      else a.speed = rng.Uniform(0.8, 1.2);
      a.count = a.direction == Direction::kForward || a.direction == Direction::kBackward ? rng.Int(8, 16) : rng.Int(3, 6);
      break;
    case Family::kRun:
      a.direction = LocomotionDirection(rng, 0.6, 0.2);
      if (a.direction == Direction::kForward) a.speed = rng.Uniform(3.0, 4.5);
      else if (a.direction == Direction::kBackward) a.speed = rng.Uniform(2.2, 3.0);
      else a.speed = rng.Uniform(1.2, 1.6);
      a.count = a.direction == Direction::kForward || a.direction == Direction::kBackward ? rng.Int(8, 16) : rng.Int(3, 6);
      break;
    case Family::kSideStep: a.count = rng.Int(1, 3); break;
    case Family::kTurn: a.angle_deg = rng.Pick(std::vector<double>{90.0, 90.0, 180.0, 180.0, 360.0}); break;
    case Family::kWalkCircle:
      a.angle_deg = rng.Chance(0.7) ? 360.0 : 180.0;
      a.speed = rng.Uniform(0.8, 1.3);
      a.count = a.angle_deg > 270 ? rng.Int(12, 18) : rng.Int(7, 10);
      break;
    case Family::kMarch: a.count = rng.Int(6, 14); break;
    case Family::kSquat: a.count = rng.Int(1, 4); a.variant = rng.Int(0, 2); break;
    case Family::kLunge: a.count = rng.Int(1, 3); a.variant = rng.Int(0, 2); break;
    case Family::kJumpInPlace: a.count = rng.Int(1, 4); break;
    case Family::kJumpForward: a.count = rng.Int(1, 3); break;
    case Family::kJumpingJacks: a.count = rng.Int(3, 8); a.tempo = rng.Uniform(0.85, 1.2); break;
    case Family::kHop: a.count = rng.Int(3, 8); break;
    case Family::kFrontKick:
    case Family::kSideKick: a.count = rng.Int(1, 3); a.variant = rng.Int(0, 1); break;
    case Family::kJab:
      a.side = rng.Chance(0.7) ? corpus::kLeft : corpus::kRight;
      a.count = rng.Int(1, 4);
      a.variant = rng.Int(0, 1);
      break;
    case Family::kPunch: a.count = rng.Int(1, 5); a.both = a.count > 1 && rng.Chance(0.3); break;
    case Family::kUppercut: a.count = rng.Int(1, 3); break;
    case Family::kBoxingCombo: a.count = rng.Int(3, 6); break;
    case Family::kWave: a.count = rng.Int(2, 6); break;
    case Family::kWaveBoth: a.count = rng.Int(2, 6); a.both = true; break;
    case Family::kRaiseArms: a.variant = rng.Int(0, 2); a.both = rng.Chance(0.7); a.count = rng.Int(1, 3); break;
    case Family::kClap: a.count = rng.Int(3, 10); a.tempo = rng.Uniform(0.8, 1.4); break;
    case Family::kBow: a.count = rng.Int(1, 2); a.amplitude = rng.Uniform(0.6, 1.5); a.variant = rng.Int(0, 1); break;
    case Family::kStretch: a.variant = rng.Int(0, 2); a.count = rng.Int(1, 2); break;
    case Family::kBalance: a.variant = rng.Int(0, 1); a.amplitude = rng.Uniform(0.7, 1.8); break;
    case Family::kDance: a.variant = rng.Chance(0.65) ? 0 : 1; a.count = rng.Int(6, 16); break;
    case Family::kArmCircles: a.variant = rng.Int(0, 1); a.count = rng.Int(3, 8); break;
    case Family::kToeTouch: a.count = rng.Int(1, 3); break;
    case Family::kLookAround: a.count = rng.Int(1, 2); a.variant = rng.Chance(0.2) ? 1 : 0; break;
    case Family::kSwim: a.variant = rng.Int(0, 1); break;
    case Family::kViolin: a.count = rng.Int(3, 8); break;
    case Family::kCarryBox: a.speed = rng.Uniform(0.7, 1.2); a.count = rng.Int(4, 10); break;
    case Family::kClimbLadder: a.count = rng.Int(2, 5); break;
    case Family::kCount: break;
  }
  return a;
}

std::vector<Family> GroundedFamilies() {
  std::vector<Family> families;
  for (int f = 0; f < static_cast<int>(Family::kCount); ++f) {
    if (!corpus::IsFlaggedFamily(static_cast<Family>(f))) families.push_back(static_cast<Family>(f));
  }
  return families;
}

std::vector<Family> FlaggedFamilies() {
  return {Family::kSwim, Family::kViolin, Family::kCarryBox, Family::kClimbLadder};
}

corpus::ClipResult Build(const corpus::BodyShape& body, double stance_width, const corpus::StancePosture& posture,
                         std::uint64_t seed, const std::vector<ActionSpec>& actions, int lead_in, int lead_out, int gap,
                         double liveliness) {
  corpus::ClipBuilder builder(body, stance_width, seed, posture);
  builder.Idle(lead_in);
  for (size_t i = 0; i < actions.size(); ++i) {
    builder.Perform(actions[i]);
    if (i + 1 < actions.size()) builder.Idle(gap);
  }
  builder.Idle(lead_out);
  if (builder.num_frames() < kMinFrames) builder.Idle(kMinFrames - builder.num_frames());
  return builder.Finish(liveliness);
}

// Whether a clip is one gait forwards or backwards (the clips that CropToSteadyGait may cut).
bool IsStraightGait(const std::vector<ActionSpec>& actions) {
  if (actions.size() != 1) return false;
  const ActionSpec& a = actions.front();
  const bool gait = a.family == Family::kWalk || a.family == Family::kJog || a.family == Family::kRun;
  return gait && (a.direction == Direction::kForward || a.direction == Direction::kBackward);
}

// Cuts a gait clip to where its pelvis moves at full speed: from the first to the last frame whose
// horizontal pelvis speed, averaged over half a second, is at least 90% of its top. A capture
// that starts and ends mid-stride, as most recorded locomotion clips do. Returns false (and
// leaves the clip alone) when that would keep fewer than kMinFrames.
bool CropToSteadyGait(corpus::ClipResult* result) {
  const JointPositions& joints = result->joints;
  const int n = static_cast<int>(joints.rows());
  std::vector<double> step(static_cast<size_t>(n), 0.0), speed(static_cast<size_t>(n), 0.0);
  for (int f = 1; f < n; ++f) step[f] = std::hypot(joints(f, 0) - joints(f - 1, 0), joints(f, 2) - joints(f - 1, 2));
  constexpr int kHalfWindow = 5;
  double top = 0.0;
  for (int f = 0; f < n; ++f) {
    const int a = std::max(1, f - kHalfWindow), b = std::min(n - 1, f + kHalfWindow);
    double sum = 0.0;
    for (int k = a; k <= b; ++k) sum += step[k];
    speed[f] = b >= a ? sum / (b - a + 1) : 0.0;
    top = std::max(top, speed[f]);
  }
  int first = 0, last = n - 1;
  while (first < n && speed[first] < 0.9 * top) ++first;
  while (last > first && speed[last] < 0.9 * top) --last;
  const int kept = last - first + 1;
  if (top <= 0.0 || kept < kMinFrames) return false;
  result->joints = JointPositions(joints.middleRows(first, kept));
  std::erase_if(result->flights,
                [&](const corpus::Flight& f) { return f.takeoff - f.push < first || f.landing + f.absorb > last; });
  for (corpus::Flight& flight : result->flights) {
    flight.takeoff -= first;
    flight.landing -= first;
  }
  result->poses.clear();  // not kept by the corpus clip
  return true;
}

// Families whose tempo an acted style changes (the gaits keep their cadence and speed rules).
bool IsGait(Family family) {
  return family == Family::kWalk || family == Family::kJog || family == Family::kRun || family == Family::kWalkCircle;
}

// One of Bandai-2's acted styles, its traits read from that dataset's train split (per style,
// class means over its clips: ankle spacing standing and walking, the highest wrist over the
// pelvis in raise and wave clips, elbow angle, joint speed, gait arm swing and lean). Each clip
// draws its own values around them.
struct ActedStyleTraits {
  double stance_width = 0.0;  // m at body scale 1, feet apart standing
  double tempo = 1.0;         // times the tempo of non-gait actions
  double amplitude = 1.0;     // times their amplitude
  double speed = 1.0;         // times a gait's speed
  double hang_abduction = 0.0;  // rad added to the hanging arms' abduction (elbows out)
  bool hands_forward = true;    // keep the realism-2 forward carriage of the hands
  bool straight_arms = false;   // no carry bend at rest
};

ActedStyleTraits DrawActedStyle(const std::string& style, Rng& rng, corpus::StancePosture* posture) {
  ActedStyleTraits t;
  if (style == "feminine") {  // narrow stance, arms raised only to the chest with the elbows bent, slow
    t.stance_width = rng.Uniform(0.13, 0.19);
    posture->gait_width = rng.Uniform(0.85, 1.05);
    posture->arm_raise_height = rng.Uniform(0.4, 0.6);
    posture->arm_action_reach = rng.Uniform(0.55, 0.75);
    t.tempo = rng.Uniform(0.55, 0.8);
    t.amplitude = rng.Uniform(0.6, 0.85);
    t.hands_forward = false;
    t.hang_abduction = -rng.Uniform(0.0, 0.05);
    posture->arm_elbows_in = rng.Uniform(0.5, 0.9);
    posture->gait_arm_swing = rng.Uniform(0.6, 1.0);
    posture->gait_arm_reach = rng.Uniform(0.15, 0.25);
  } else if (style == "masculine") {  // wide stance, elbows out, slow and deliberate, leaning gait, bent arms
    t.stance_width = rng.Uniform(0.30, 0.38);
    posture->gait_width = rng.Uniform(0.75, 0.95);
    posture->arm_raise_height = rng.Uniform(1.0, 1.1);
    posture->arm_action_reach = rng.Uniform(0.8, 0.92);
    t.hang_abduction = rng.Uniform(0.1, 0.2);
    t.tempo = rng.Uniform(0.6, 0.85);
    posture->lean_scale *= rng.Uniform(1.8, 2.6);
    t.straight_arms = true;  // straight hanging arms, bent only while walking
    posture->walk_arm_reach = -rng.Uniform(0.1, 0.2);
    posture->gait_arm_reach = rng.Uniform(0.2, 0.3);
  } else if (style == "youthful") {  // wide stance, straight arms flung wide and high, quick, big arm swing
    t.stance_width = rng.Uniform(0.28, 0.36);
    posture->gait_width = rng.Uniform(0.6, 0.75);
    posture->arm_raise_height = rng.Uniform(1.0, 1.15);
    posture->arm_action_reach = rng.Uniform(1.25, 1.4);
    posture->arm_action_out = rng.Uniform(0.15, 0.35);
    t.tempo = rng.Uniform(1.2, 1.5);
    t.amplitude = rng.Uniform(1.1, 1.4);
    t.speed = rng.Uniform(1.05, 1.15);
    t.hang_abduction = rng.Uniform(0.05, 0.15);
    t.straight_arms = true;
    posture->gait_arm_swing = rng.Uniform(2.2, 3.0);
    posture->gait_arm_reach = rng.Uniform(0.2, 0.3);
  }
  return t;
}

}  // namespace

Caption ToDatasetCaption(const TaggedCaption& caption) {
  Caption out;
  out.text = CaptionText(caption);
  for (const CaptionWord& word : caption) {
    if (word.pos == "PUNCT") continue;
    out.tokens.push_back({word.lemma, word.pos});
  }
  return out;
}

CorpusClip GenerateCorpusClip(std::uint64_t seed, int index, const CorpusOptions& options) {
  Rng rng(corpus::ClipSeed(seed, static_cast<std::uint64_t>(index)));
  CorpusClip clip;
  char id[16];
  std::snprintf(id, sizeof(id), "%06d", index);
  clip.id = id;
  clip.body_scale = rng.Uniform(0.9, 1.1);
  double stance_width = rng.Uniform(0.17, 0.25) * clip.body_scale;
  corpus::BodyProportions proportions;
  double liveliness = 0.0;
  if (options.realism > 0.0) {
    const double r = std::min(1.0, options.realism);
    proportions.hip_drop -= r * rng.Uniform(0.0, 0.63);
    proportions.foot_pitch += r * rng.Uniform(0.0, 0.61);
    proportions.arm_hang_abduction = 0.10 + r * rng.Uniform(-0.02, 0.25);
    liveliness = r * rng.Uniform(0.5, 1.5);
    proportions.rig_posture = std::min(1.0, r * rng.Uniform(0.0, 1.0));
  }
  corpus::StancePosture posture;
  bool mid_gait = false;        // a straight gait clip cut to its steady part (CropToSteadyGait)
  if (options.realism > 1.0) {  // drawn only above 1, so that realism <= 1 keeps its clips
    const double r = std::min(1.0, options.realism - 1.0);
    posture.pelvis_forward = r * rng.Uniform(-0.01, 0.12) * clip.body_scale;
    posture.rest_extension = 0.975 + r * rng.Uniform(0.005, 0.017);
    posture.gait_width = 1.0 - r * rng.Uniform(0.1, 0.5);
    posture.lean_scale = 1.0 + r * rng.Uniform(0.0, 1.5);
    posture.hip_lean = r * rng.Uniform(0.2, 0.6);
    posture.travel_yaw = r * rng.Uniform(-0.15, 0.15);
    stance_width *= 1.0 + r * rng.Uniform(0.0, 0.35);
    proportions.arm_carry_flexion = r * rng.Uniform(0.0, 0.25);
    proportions.arm_carry_bend = r * rng.Uniform(0.0, 0.12);
    proportions.arm_carry_abduction = r * rng.Uniform(0.0, 0.15);
    mid_gait = rng.Chance(0.6 * r);
    for (double& roll : proportions.spine_roll) roll = r * rng.Uniform(-0.06, 0.06);
  }
  // Level 3 draws from its own stream, so that a clip keeps its level-2 actions and captions.
  Rng style_rng(corpus::ClipSeed(seed ^ 0x3a7c5e11d0f1e5ULL, static_cast<std::uint64_t>(index)));
  ActedStyleTraits style;
  if (options.realism > 2.0) {
    const double r = std::min(1.0, options.realism - 2.0);
    proportions.neck_posture = std::clamp(proportions.rig_posture + r * style_rng.Uniform(-0.5, 0.5), 0.0, 1.0);
    proportions.shoulder_posture = std::clamp(proportions.rig_posture + r * style_rng.Uniform(-0.5, 0.5), 0.0, 1.0);
    // Hanging arms carried as Bandai-2's train clips stand (hands about 0.17 m ahead of the pelvis,
    // elbows near 150 degrees), and raised arms held less straight and less high than the defaults.
    // (Level 4: from straight down, so that plain bodies keep the hanging arms of levels 1 and 2.)
    proportions.arm_carry_flexion = r * style_rng.Uniform(options.realism > 3.0 ? 0.0 : 0.1, 0.4);
    proportions.arm_carry_bend = r * style_rng.Uniform(0.0, 0.06);
    posture.arm_action_reach = 1.0 - r * style_rng.Uniform(0.0, 0.18);
    posture.overhead_flexion = 2.9 - r * style_rng.Uniform(0.0, 0.7);
    posture.raise_hold = 1.0 + r * style_rng.Uniform(0.0, 1.5);
    posture.wave_sway = 1.0 + r * style_rng.Uniform(0.0, 1.0);
    if (style_rng.Chance(0.6 * r)) {
      static const std::vector<std::string> styles = {"feminine", "masculine", "youthful"};
      clip.style = style_rng.Pick(styles);
      style = DrawActedStyle(clip.style, style_rng, &posture);
      stance_width = style.stance_width * clip.body_scale;
      proportions.arm_hang_abduction += style.hang_abduction;
      if (!style.hands_forward && options.realism <= 3.0) proportions.arm_carry_flexion = 0.0;
      if (style.straight_arms) proportions.arm_carry_bend = 0.0;
      proportions.arm_hang_abduction = std::max(0.02, proportions.arm_hang_abduction);
    }
  }
  const corpus::BodyShape body = corpus::BodyShape::FromProportions(clip.body_scale, proportions);
  clip.body = body;

  static const std::vector<Family> grounded = GroundedFamilies();
  static const std::vector<Family> flagged = FlaggedFamilies();
  if (rng.Chance(options.flagged_fraction)) {
    clip.actions.push_back(SampleAction(rng.Pick(flagged), rng));
  } else if (rng.Chance(options.composite_fraction)) {
    const int n = rng.Chance(0.7) ? 2 : 3;
    for (int i = 0; i < n; ++i) {
      Family family = rng.Pick(grounded);
      while (!clip.actions.empty() && clip.actions.back().family == family) family = rng.Pick(grounded);
      clip.actions.push_back(SampleAction(family, rng));
    }
  } else {
    clip.actions.push_back(SampleAction(rng.Pick(grounded), rng));
  }

  if (options.realism > 2.0) {  // waves as long as a captured one (Bandai-2's last about 6 s)
    for (ActionSpec& action : clip.actions) {
      if (action.family == Family::kWave || action.family == Family::kWaveBoth) action.count = style_rng.Int(2, 14);
    }
  }
  if (!clip.style.empty()) {
    for (ActionSpec& action : clip.actions) {
      if (IsGait(action.family)) {
        action.speed *= style.speed;
      } else {
        action.tempo *= style.tempo;
        action.amplitude *= style.amplitude;
      }
    }
  }

  int lead_in = rng.Int(2, 6), lead_out = rng.Int(2, 6);
  const int gap = rng.Int(0, 4);
  if (clip.actions.front().family == Family::kSwim) lead_in = lead_out = 0;  // starts in the stroke
  const std::uint64_t motion_seed = rng.Next();
  corpus::ClipResult result =
      Build(body, stance_width, posture, motion_seed, clip.actions, lead_in, lead_out, gap, liveliness);
  // Too long for 10 s: fewer steps and repetitions (then fewer actions) until it fits.
  for (int attempt = 0; result.joints.rows() > kMaxFrames && attempt < 12; ++attempt) {
    bool shrunk = false;
    for (ActionSpec& action : clip.actions) {
      const int floor = action.family == Family::kJog || action.family == Family::kRun ? 7 : 1;
      if (action.count > floor) {
        action.count = std::max(floor, action.count * 3 / 4);
        shrunk = true;
      }
      if (action.family == Family::kBalance && action.amplitude > 0.8) {
        action.amplitude *= 0.75;
        shrunk = true;
      }
      if (action.family == Family::kTurn && action.angle_deg > 180) {
        action.angle_deg = 180;
        shrunk = true;
      }
    }
    if (!shrunk && clip.actions.size() > 1) clip.actions.pop_back();
    result = Build(body, stance_width, posture, motion_seed, clip.actions, lead_in, lead_out, gap, liveliness);
  }
  if (result.joints.rows() > kMaxFrames) {
    // Still too long (a slow single action): keep the first 10 s. Every action starts from
    // rest, so the cut lands in a valid pose; the pose solve already ran on the whole clip.
    result.joints.conservativeResize(kMaxFrames, Eigen::NoChange);
    std::erase_if(result.flights, [](const corpus::Flight& f) { return f.landing >= kMaxFrames; });
  }
  const bool from_rest = !(mid_gait && IsStraightGait(clip.actions) && CropToSteadyGait(&result));
  clip.joints = std::move(result.joints);
  clip.flights = std::move(result.flights);
  clip.diagnostics = result.diagnostics;
  clip.stance_height_clamps = result.stance_height_clamps;
  clip.captions = corpus::MakeCaptions(clip.actions, rng, 3, clip.body_scale, from_rest);
  if (!clip.style.empty()) {  // the style named in every caption, as Bandai-2's are
    const std::vector<std::string>& phrases = StylePhrasesFor(clip.style);
    for (TaggedCaption& caption : clip.captions) AddStylePhrase(caption, style_rng.Pick(phrases));
  }
  if (clip.actions.size() == 1) {
    clip.category = corpus::FamilyName(clip.actions.front().family);
    clip.flag = corpus::FlagName(clip.actions.front().family);
  } else {
    clip.category = "composite";
    clip.flag = "grounded";
  }
  return clip;
}

std::vector<CorpusClip> GenerateCorpus(const CorpusOptions& options, const std::function<void(int, int)>& progress) {
  const int total = std::max(0, options.clips);
  std::vector<CorpusClip> clips(static_cast<size_t>(total));
  const int threads = std::clamp(options.threads, 1, 64);
  std::atomic<int> next{0}, done{0};
  auto work = [&] {
    for (int i = next++; i < total; i = next++) {
      clips[static_cast<size_t>(i)] = GenerateCorpusClip(options.seed, i, options);
      ++done;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  if (threads == 1) {  // on the calling thread: progress after every clip
    for (int i = 0; i < total; ++i) {
      clips[static_cast<size_t>(i)] = GenerateCorpusClip(options.seed, i, options);
      if (progress) progress(i + 1, total);
    }
  } else if (!progress) {
    work();
  } else {
    while (done.load() < total) {
      progress(done.load(), total);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  for (std::thread& thread : pool) thread.join();
  if (progress) progress(total, total);
  return clips;
}

DatasetSplits CorpusSplits(const std::vector<std::string>& ids, std::uint64_t seed, double train_fraction,
                           double val_fraction) {
  std::vector<std::string> order = ids;
  std::sort(order.begin(), order.end());
  Rng rng(seed ^ 0x5b11c0ffee5eedULL);
  for (size_t i = order.size(); i > 1; --i) {
    std::swap(order[i - 1], order[static_cast<size_t>(rng.Int(0, static_cast<int>(i) - 1))]);
  }
  const size_t n = order.size();
  const size_t train = static_cast<size_t>(std::llround(train_fraction * n));
  const size_t val = std::min(n - train, static_cast<size_t>(std::llround(val_fraction * n)));
  DatasetSplits splits;
  splits.train.assign(order.begin(), order.begin() + static_cast<long>(train));
  splits.val.assign(order.begin() + static_cast<long>(train), order.begin() + static_cast<long>(train + val));
  splits.test.assign(order.begin() + static_cast<long>(train + val), order.end());
  for (auto* split : {&splits.train, &splits.val, &splits.test}) std::sort(split->begin(), split->end());
  return splits;
}

CorpusSummary WriteCorpus(const std::string& dir, const CorpusOptions& options, bool overwrite,
                          const std::function<void(const char*, int, int)>& progress) {
  CorpusSummary summary;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<CorpusClip> clips = GenerateCorpus(options, [&](int done, int total) {
    if (progress) progress("generate", done, total);
  });
  const auto t1 = std::chrono::steady_clock::now();
  summary.generation_s = std::chrono::duration<double>(t1 - t0).count();

  std::vector<ClipToWrite> to_write;
  std::vector<std::string> ids;
  nlohmann::ordered_json meta;
  meta["generator"] = "rfb corpus make";
  meta["seed"] = options.seed;
  meta["clips"] = options.clips;
  meta["realism"] = options.realism;
  meta["fps"] = kHumanML3DFps;
  meta["flag_values"] = {"grounded", "non_grounded", "object_interaction"};
  nlohmann::ordered_json per_clip = nlohmann::ordered_json::array();
  nlohmann::ordered_json flagged_ids = nlohmann::ordered_json::array();
  for (CorpusClip& clip : clips) {
    ClipToWrite out;
    out.id = clip.id;
    out.joints = std::move(clip.joints);
    for (const TaggedCaption& caption : clip.captions) out.captions.push_back(ToDatasetCaption(caption));
    out.category = clip.category;
    ids.push_back(clip.id);
    nlohmann::ordered_json families = nlohmann::ordered_json::array();
    for (const ActionSpec& action : clip.actions) families.push_back(corpus::FamilyName(action.family));
    per_clip.push_back({{"id", clip.id},
                        {"category", clip.category},
                        {"families", families},
                        {"flag", clip.flag},
                        {"body_scale", std::round(clip.body_scale * 1e4) / 1e4},
                        {"frames", out.joints.rows()}});
    if (options.realism > 2.0) per_clip.back()["style"] = clip.style;
    if (clip.flag != "grounded") {
      flagged_ids.push_back(clip.id);
      ++summary.flagged;
    }
    if (clip.actions.size() > 1) ++summary.composites;
    summary.frames += out.joints.rows();
    to_write.push_back(std::move(out));
  }
  clips.clear();
  meta["flagged"] = flagged_ids;
  meta["clips_meta"] = per_clip;
  const DatasetSplits splits = CorpusSplits(ids, options.seed, options.train_fraction, options.val_fraction);
  if (progress) progress("write", 0, static_cast<int>(to_write.size()));
  WriteOptions write_options;
  write_options.overwrite = overwrite;
  write_options.progress = [&](int done, int total) {
    if (progress) progress("write", done, total);
  };
  WriteHumanML3DDataset(dir, to_write, splits, write_options);
  WriteFileAtomically((std::filesystem::path(dir) / "corpus.json").string(), meta.dump(1) + "\n");
  if (progress) progress("write", static_cast<int>(to_write.size()), static_cast<int>(to_write.size()));
  summary.clips = static_cast<int>(to_write.size());
  summary.writing_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  return summary;
}

}  // namespace rfb::motion
