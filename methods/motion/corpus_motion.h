// The synthetic corpus's motion generator: procedural, seeded, kinematically clean actions on
// the corpus body (corpus_body.h), composed into clips.
//
// How a clip is made:
//   - every action starts and ends standing at rest (feet planted, arms hanging), so actions
//     compose with continuous positions and zero velocity at the joins;
//   - feet follow footsteps: a planted foot does not move at all; a swinging foot moves from one
//     plant to the next on a minimum-jerk path, lifting off vertically first; locomotion plants
//     each foot where the body's path will be at mid-stance ("foot placement-driven");
//   - legs and arms reach their targets with analytic two-bone IK; the pelvis height is the
//     action's wish, lowered (smoothly) wherever a planted leg could not reach its foot;
//   - flight phases (jumps, hops, running, jumping jacks) are ballistic: the pelvis follows a
//     parabola under g = 9.81 m/s^2 between the last and the first frame with a planted foot,
//     with constant horizontal velocity; the stance phases around them are cubic Hermite arcs
//     matched to the take-off and landing velocities.
// Everything is deterministic given the Rng's seed (no global state, no std:: distributions).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "methods/motion/corpus_body.h"
#include "methods/motion/skeleton.h"
#include "sim/util/random.h"

namespace rfb::motion::corpus {

constexpr double kGravity = 9.81;  // m/s^2
constexpr double kFrameTime = 1.0 / kHumanML3DFps;

// A small deterministic generator (SplitMix64Stream, sim/util/random.h), the same on every
// platform and standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : stream_(seed) {}
  std::uint64_t Next();
  double Uniform();                          // [0, 1)
  double Uniform(double lo, double hi);      // [lo, hi)
  int Int(int lo, int hi);                   // [lo, hi], inclusive
  bool Chance(double probability);
  template <typename T>
  const T& Pick(const std::vector<T>& items) {
    return items[static_cast<size_t>(Int(0, static_cast<int>(items.size()) - 1))];
  }

 private:
  SplitMix64Stream stream_;
};

// Mixes a corpus seed and a clip index into the clip's own seed.
std::uint64_t ClipSeed(std::uint64_t corpus_seed, std::uint64_t clip_index);

enum class Family {
  kWalk, kJog, kRun, kSideStep, kTurn, kWalkCircle, kMarch, kSquat, kLunge, kJumpInPlace, kJumpForward,
  kJumpingJacks, kHop, kFrontKick, kSideKick, kJab, kPunch, kUppercut, kBoxingCombo, kWave, kWaveBoth,
  kRaiseArms, kClap, kBow, kStretch, kBalance, kDance, kArmCircles, kToeTouch, kLookAround,
  // Non-grounded or object-interaction behaviour (flagged; PP-Opt's quality control drops them).
  kSwim, kViolin, kCarryBox, kClimbLadder,
  kCount
};

const char* FamilyName(Family family);           // "walk", "jumping_jacks", ...
bool IsFlaggedFamily(Family family);              // swim, violin, carry_box, climb_ladder
const char* FlagName(Family family);              // "grounded", "non_grounded", "object_interaction"

enum class Direction { kForward, kBackward, kLeft, kRight };

// One action and its parameters (all used by the motion and by the captions).
struct ActionSpec {
  Family family = Family::kWalk;
  Direction direction = Direction::kForward;  // locomotion direction, or turn / lean side
  Side side = kLeft;                          // limb
  bool both = false;                          // both limbs (waves, raised arms)
  int count = 1;                              // steps or repetitions
  double speed = 1.0;                         // m/s for locomotion
  double amplitude = 1.0;                     // relative size of the movement (about 0.6 - 1.4)
  double tempo = 1.0;                         // relative rate (about 0.75 - 1.35)
  double angle_deg = 90.0;                    // turns
  int variant = 0;                            // family-specific style
};

// A registered flight phase: the last frame with a planted foot before it and the first after.
struct Flight {
  int takeoff = 0;
  int landing = 0;
  int push = 6;    // stance frames before takeoff that shape the pelvis arc
  int absorb = 6;  // stance frames after landing
};

struct ClipResult {
  JointPositions joints;             // frames x 66
  std::vector<PoseFrame> poses;      // the poses they came from
  std::vector<Flight> flights;
  PoseDiagnostics diagnostics;
  int stance_height_clamps = 0;      // frames where the pelvis arc had to be lowered to keep a foot planted
};

// How one person stands, beyond the body's proportions. The defaults are HumanML3D-like: the
// pelvis straight above the feet, knees a little bent. Captured people differ: many stand with
// the pelvis ahead of the ankles (the legs sloping back from the hips, as Bandai-2's standing
// clips do by about 9 cm) and the knees straighter or softer, and they run and walk with the feet
// trailing further behind.
struct StancePosture {
  double pelvis_forward = 0.0;    // m, pelvis ahead of the point between the feet, in every frame
  double rest_extension = 0.975;  // standing hip-ankle distance / leg length
  // Walking and running feet land closer to the line of travel than they stand: the steps'
  // distance from the path as a fraction of the standing half width (running takes this squared).
  double gait_width = 1.0;
  double lean_scale = 1.0;  // times the forward trunk lean of walking, jogging and running
  double hip_lean = 0.0;    // the pelvis pitched forward by this fraction of that lean as well
  // rad, the hips and shoulders turned from the direction of travel while walking or running
  // (a crabbing gait; a capture rig's hip joints set asymmetrically reads the same).
  double travel_yaw = 0.0;
  // An acted style (corpus realism 3): how raised and waving arms are held and how the arms
  // swing in a gait. The defaults leave every clip as before.
  double arm_raise_height = 1.0;  // times the raise angles and the waving hand's height over the shoulder
  double arm_action_reach = 1.0;  // times the shoulder-wrist reach of raised and waving arms (< 1: elbows bent)
  double arm_action_out = 0.0;    // rad, raised and waving arms held further out to the side
  double gait_arm_swing = 1.0;    // times a gait's arm swing
  double gait_arm_reach = 0.0;    // added to a jog's or run's arm reach (> 0: straighter elbows)
  double arm_elbows_in = 0.0;     // 0-1, raised and waving arms' elbows turned down, close to the body
  double walk_arm_reach = 0.0;    // added to a walk's arm reach (< 0: elbows bent while walking)
  double wave_sway = 1.0;         // times the waving hand's side-to-side travel
  double raise_hold = 1.0;        // times how long raised arms are held up
  double overhead_flexion = 2.9;  // rad, arms raised overhead: how far forward-up (pi = straight up)
};

class ClipBuilder {
 public:
  ClipBuilder(const BodyShape& body, double stance_width_m, std::uint64_t seed, const StancePosture& posture = {});

  // Appends the frames of one action (from rest to rest).
  void Perform(const ActionSpec& spec);
  // Appends standing frames.
  void Idle(int frames);
  int num_frames() const { return static_cast<int>(frames_.size()); }

  // Solves the pelvis heights and the swing feet, then computes the joints. With `liveliness`
  // > 0 the upper body is never quite still, as a captured person's is not: slow smooth sway of
  // the spine and head and drift of the hands (a few degrees and centimetres times liveliness,
  // 0.2-1.5 Hz). Bones stay rigid and the feet are untouched.
  ClipResult Finish(double liveliness = 0.0);

  const BodyShape& body() const { return body_; }

 private:
  struct PelvisKey {
    int frame = 0;
    Vector3d position = Vector3d::Zero();  // y ignored
    double heading = 0.0;
    Vector3d velocity = Vector3d::Zero();  // m/s (y ignored)
    double heading_rate = 0.0;              // rad/s
  };
  struct Path;
  struct GaitStep {
    Side side = kLeft;
    int liftoff = 0;    // last planted frame before the swing
    int touchdown = 0;  // first planted frame after it
    double lateral = 0.0;  // plant offset from the path, along the body's left, m
    double lift = 0.05;
  };

  PoseFrame RestPose() const;
  int Append(int frames);  // rest frames; returns the first new frame
  Vector3d RestPelvis() const;
  double RestHeight() const { return rest_height_; }
  void PlantStep(Side side, int liftoff, int touchdown, const Vector3d& target, double yaw, double lift,
                 double pitch_amplitude);
  void SwingWithBody(Side side, int liftoff, int touchdown, const Vector3d& from, const Vector3d& to);
  void ApplyPelvisKeys(const std::vector<PelvisKey>& keys, int first, int last);
  void SetDesiredHeight(int first, int last, double height);
  void BlendArms(int first, int last, int ramp, const ArmPose (&arms)[2]);
  void AddUpperBodySway(double liveliness);
  void AddFlight(int takeoff, int landing, int push, int absorb);
  double Envelope(int frame, int first, int last, int ramp) const;
  // Progress along a gait's path per frame (first..end): smoothstep speed ramps up to
  // ramp_up_end and down from ramp_down_start, the speed held constant through every flight
  // phase of `steps` (horizontal velocity only changes while a foot is on the ground).
  struct GaitProfile {
    int first = 0;
    std::vector<double> progress;  // 0..1
    std::vector<double> speed;     // fraction of the full speed
    double distance_frames = 0.0;  // path length in frames at full speed
  };
  static GaitProfile MakeProfile(const std::vector<GaitStep>& steps, int first, int end, int ramp_up_end,
                                 int ramp_down_start);
  void RunGait(const Path& path, const std::vector<GaitStep>& steps, const GaitProfile& profile, int end,
               double arm_swing, double lean, double desired_height, bool march);

  // Actions.
  void Locomote(const ActionSpec& spec);
  void LocomoteSideways(const ActionSpec& spec);
  void TurnInPlace(const ActionSpec& spec);
  void WalkCircle(const ActionSpec& spec);
  void March(const ActionSpec& spec);
  void SideStep(const ActionSpec& spec);
  void Squat(const ActionSpec& spec);
  void Lunge(const ActionSpec& spec);
  void Jump(const ActionSpec& spec, double distance_m);
  void JumpingJacks(const ActionSpec& spec);
  void Hop(const ActionSpec& spec);
  void Kick(const ActionSpec& spec, bool side_kick);
  void Strikes(const ActionSpec& spec, const std::vector<int>& strikes, bool step_into_stance);
  void Wave(const ActionSpec& spec);
  void StyleWavingHand(Side side, Vector3d* hand) const;
  Vector3d ElbowsIn(const Vector3d& pole) const;         // an elbow hint turned down by arm_elbows_in  // StancePosture's acted style on a waving hand
  void RaiseArms(const ActionSpec& spec);
  void Clap(const ActionSpec& spec);
  void Bow(const ActionSpec& spec);
  void Stretch(const ActionSpec& spec);
  void Balance(const ActionSpec& spec);
  void Dance(const ActionSpec& spec);
  void ArmCircles(const ActionSpec& spec);
  void ToeTouch(const ActionSpec& spec);
  void LookAround(const ActionSpec& spec);
  void Swim(const ActionSpec& spec);
  void Violin(const ActionSpec& spec);
  void CarryBox(const ActionSpec& spec);
  void ClimbLadder(const ActionSpec& spec);

  BodyShape body_;
  double half_width_;
  Rng rng_;
  StancePosture posture_;
  double rest_height_;
  std::vector<PoseFrame> frames_;
  std::vector<Flight> flights_;
  Vector3d foot_position_[2];
  double foot_yaw_[2];
  double heading_ = 0.0;
};

}  // namespace rfb::motion::corpus
