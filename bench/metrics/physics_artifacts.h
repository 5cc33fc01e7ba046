// Physics artifacts of kinematic motion: Penetrate, Float, Skate (REFERENCES.md §6, the
// PhysDiff definitions as UHC implements them), and PP-Opt's per-step plausibility reward terms
// r_sk, r_fl, r_pen (paper eq. 3-7). Pure functions on Eigen arrays; see foot_contact.h for the
// foot points, their sole offsets and the up axis.
//
// With joints instead of a body mesh, the "points" are the sole points of the foot joints
// (HumanML3DFeet(): ankles 7, 8 at 0.045 m above the sole, toes 10, 11 on it). Units: all three
// metrics are reported in millimetres (PhysDiff's unit); Skate is millimetres per frame at the
// clip's own frame rate (20 fps for HumanML3D). The paper's table uses an undisclosed scale:
// compare effects, not absolute values.
//
//   Penetrate = mean over frames of the depth of the lowest sole point below the floor
//               (0 in frames where it is not below; depths under 1 nm are round-off and count 0).
//   Float     = mean over frames of the height of the lowest sole point when that height is
//               above the tolerance (0 otherwise). Flight phases count as floating, as in PhysDiff.
//   Skate     = mean over consecutive frame pairs of the mean horizontal displacement of the
//               foot points that are in contact (sole height <= contact_height_m) in both frames
//               (0 for a pair without such points).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "bench/metrics/foot_contact.h"

namespace rfb::metrics {

struct PhysicsArtifactOptions {
  FootModel feet = HumanML3DFeet();
  double float_tolerance_m = 0.005;  // 5 mm, as PhysDiff
  // A foot point is in contact for Skate when its sole is at most this high. Planted HumanML3D
  // toes sit 0-3.5 cm above its floor (the floor is the clip's lowest joint); at 3 cm swing
  // feet skimming the floor start to count (steps of 0.2 m per frame on the real sample), at
  // 2 cm they do not (largest counted step 0.08 m, median 1.2 mm): 2 cm.
  double contact_height_m = 0.02;
};

struct PhysicsArtifacts {
  double penetrate_mm = 0.0;
  double float_mm = 0.0;
  double skate_mm = 0.0;  // per frame
};

double PenetrateMm(const PointTrajectories& positions, const PhysicsArtifactOptions& options = {});
double FloatMm(const PointTrajectories& positions, const PhysicsArtifactOptions& options = {});
double SkateMm(const PointTrajectories& positions, const PhysicsArtifactOptions& options = {});
PhysicsArtifacts ComputePhysicsArtifacts(const PointTrajectories& positions, const PhysicsArtifactOptions& options = {});

// Frame-weighted mean of several clips' artifacts (weights: frames for Penetrate and Float,
// frame pairs for Skate), i.e. the metrics of the clips' frames pooled.
struct ClipArtifacts {
  PhysicsArtifacts artifacts;
  int frames = 0;
};
PhysicsArtifacts PoolArtifacts(const std::vector<ClipArtifacts>& clips);

// --- PP-Opt reward terms (one control step t; one entry per foot) ---------------------------
//
//   r_sk  = exp(-|| (p_f^t - p_f^{t-1}) * I_c^t * I_c^{t-1} ||^2)
//   r_fl  = exp(-|| (z_f^t - z_g) * I_fl^t ||^2),  I_fl: expected in contact (the reference's
//                                                   contact label) and above the ground
//   r_pen = exp(-|| (z_g - z_f^t) * I_pen^t ||^2), I_pen: below the ground
// The norm runs over the feet (stacked 3-d displacements for r_sk). The paper writes the
// distances in metres with no scale, which makes centimetre errors cost almost nothing;
// `length_scale_m` divides every distance first (1 = the paper's form; a tracker may choose
// e.g. 0.05 m). Each term lies in (0, 1], 1 = no artifact.
struct PlausibilityTerms {
  double skate = 1.0;
  double floating = 1.0;
  double penetration = 1.0;
  double Total() const { return skate + floating + penetration; }  // J_t
};

using FootPositions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;  // feet x 3, m
using FootFlags = Eigen::Array<bool, Eigen::Dynamic, 1>;                          // per foot

double SkateReward(const FootPositions& previous, const FootPositions& current, const FootFlags& contact_previous,
                   const FootFlags& contact_current, double length_scale_m = 1.0);
// `heights_m`: foot (sole) height z_f minus ground height z_g, per foot.
double FloatReward(const Eigen::VectorXd& heights_m, const FootFlags& expected_contact, double length_scale_m = 1.0);
double PenetrationReward(const Eigen::VectorXd& heights_m, double length_scale_m = 1.0);
PlausibilityTerms PlausibilityReward(const FootPositions& previous, const FootPositions& current, const FootFlags& contact_previous,
                                     const FootFlags& contact_current, const Eigen::VectorXd& heights_m,
                                     const FootFlags& expected_contact, double length_scale_m = 1.0);

}  // namespace rfb::metrics
