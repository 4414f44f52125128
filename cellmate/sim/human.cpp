// cellmate/sim/human.cpp — avatar geometry, skeleton, posture and the script executor (see human.hpp).
//
// How a script runs: each action is a few *stages* (e.g. pick_place: go to the item and grasp, lift, carry and
// release, retreat). A stage is planned when it begins, from the avatar's exact state and the objects' current
// positions in mjData, into a short queue of *phases* (hold, turn in place, walk, move hand(s)); each phase has
// a duration fixed when it is planned. Phases only interpolate numbers, so update() is a few sin/cos, one
// two-link IK per arm and 16 quaternions (no allocation, no search).
//
// Speed limit, by construction (cap = max_speed(), 2 m/s):
//  - walk: the pelvis moves at v ≤ cap in the floor plane; the gait's pelvis bob and arm swing add at most
//    v·k·C (bound derived at gait_gain()), so the gait amplitude k is chosen to keep v(1 + kC) ≤ 0.97 cap.
//  - turn in place: peak yaw rate ω (min-jerk, 1.875·Δψ/T) is chosen so that ω · (hand distance from the
//    pelvis axis) ≤ 0.9 cap; the pelvis does not move.
//  - hand phase: the hand follows a straight min-jerk path whose peak speed 1.875·D/T is ≤ the action's speed
//    ≤ cap; the trunk lean changes
//    over the same profile, slow enough that a hanging arm's hand (carried by the shoulder, hs·β̇) stays below 0.9 cap.
//    Arms are stowed (hanging or in the carry pose) before any turn or walk, so a hand never follows a world point
//    while the body moves under it.
#include "cellmate/sim/human.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "cellmate/core/angles.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/sim/mjcf_text.hpp"

namespace cellmate::sim {
namespace {

using io::ActionType;
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr double kDefaultCap = 2.0;  // m/s, pelvis and hands
constexpr double kStepLength = 0.7;  // m
constexpr double kStride = 2.0 * kStepLength;
constexpr double kGaitRamp = 0.7;        // m walked over which the gait fades in and out (one step)
constexpr double kArmSwing = 0.2;        // rad, peak shoulder flexion swing at full gait amplitude
constexpr double kKneeSwing = 0.6;       // rad, peak swing-leg knee flexion
constexpr double kMaxLean = 1.0;         // rad, deepest trunk flexion the stance planner uses
constexpr double kLeanStep = 0.05;       // rad, its search grid
constexpr double kReachFraction = 0.92;  // of the straight arm: keeps the elbow a little bent at targets
constexpr double kMinForward = 0.25;     // m, closest a target may be in front of the shoulder plane
constexpr double kTurnRate = 2.0;        // rad/s, peak yaw rate
constexpr double kStepSpeed = 1.0;       // m/s, steps a hand action takes to get within reach
constexpr double kGap = 0.01;            // m, hand stand-off before a push
constexpr double kBodyClearance = 0.25;  // m, leave_zone keeps the body centre this far from tables and conveyors
constexpr double kMinHandTime = 0.2;     // s
constexpr double kApproachHeight = 0.1;  // m, hands arrive from above and leave upwards by this
constexpr double kMinJerkPeak = 1.875;   // peak of ds/dτ for the quintic min-jerk profile

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }
double min_jerk(double tau) {
  tau = clamp01(tau);
  return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
}
double smoothstep(double x) {
  x = clamp01(x);
  return x * x * (3.0 - 2.0 * x);
}
bool finite(const Vec3& v) { return v.allFinite(); }
double angle_between(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

constexpr int J(HumanJoint j) { return static_cast<int>(j); }
constexpr std::size_t JS(HumanJoint j) { return static_cast<std::size_t>(j); }

struct SegmentDef {
  const char* name;
  HumanJoint a, b;  // capsule axis a → b (a == b: sphere)
  int skin;         // 0 clothing, 1 skin, 2 shoes
};
constexpr std::array<SegmentDef, kHumanSegmentCount> kSegments{{
    {"torso", HumanJoint::kPelvis, HumanJoint::kNeck, 0},
    {"shoulders", HumanJoint::kShoulderR, HumanJoint::kShoulderL, 0},
    {"hips", HumanJoint::kHipR, HumanJoint::kHipL, 0},
    {"head", HumanJoint::kHead, HumanJoint::kHead, 1},
    {"upper_arm_l", HumanJoint::kShoulderL, HumanJoint::kElbowL, 0},
    {"upper_arm_r", HumanJoint::kShoulderR, HumanJoint::kElbowR, 0},
    {"forearm_l", HumanJoint::kElbowL, HumanJoint::kWristL, 1},
    {"forearm_r", HumanJoint::kElbowR, HumanJoint::kWristR, 1},
    {"hand_l", HumanJoint::kWristL, HumanJoint::kHandL, 1},
    {"hand_r", HumanJoint::kWristR, HumanJoint::kHandR, 1},
    {"thigh_l", HumanJoint::kHipL, HumanJoint::kKneeL, 0},
    {"thigh_r", HumanJoint::kHipR, HumanJoint::kKneeR, 0},
    {"shank_l", HumanJoint::kKneeL, HumanJoint::kAnkleL, 0},
    {"shank_r", HumanJoint::kKneeR, HumanJoint::kAnkleR, 0},
    {"foot_l", HumanJoint::kAnkleL, HumanJoint::kToeL, 2},
    {"foot_r", HumanJoint::kAnkleR, HumanJoint::kToeR, 2},
}};

constexpr HumanJoint kShoulder[2] = {HumanJoint::kShoulderL, HumanJoint::kShoulderR};
constexpr HumanJoint kElbow[2] = {HumanJoint::kElbowL, HumanJoint::kElbowR};
constexpr HumanJoint kWrist[2] = {HumanJoint::kWristL, HumanJoint::kWristR};
constexpr HumanJoint kHand[2] = {HumanJoint::kHandL, HumanJoint::kHandR};
constexpr HumanJoint kHip[2] = {HumanJoint::kHipL, HumanJoint::kHipR};
constexpr HumanJoint kKnee[2] = {HumanJoint::kKneeL, HumanJoint::kKneeR};
constexpr HumanJoint kAnkle[2] = {HumanJoint::kAnkleL, HumanJoint::kAnkleR};
constexpr HumanJoint kToe[2] = {HumanJoint::kToeL, HumanJoint::kToeR};
constexpr double kSideSign[2] = {1.0, -1.0};  // +y is the avatar's left

// Heading-frame helpers: a point (x fwd, y left, absolute z) and a direction.
struct Frame {
  double c, s, bx, by;
  Frame(const Vec2& base, double heading) : c(std::cos(heading)), s(std::sin(heading)), bx(base.x()), by(base.y()) {}
  Vec3 point(double x, double y, double z) const { return {bx + c * x - s * y, by + s * x + c * y, z}; }
  Vec3 dir(double x, double y, double z) const { return {c * x - s * y, s * x + c * y, z}; }
  Vec3 to_local(const Vec3& p) const {
    const double dx = p.x() - bx, dy = p.y() - by;
    return {c * dx + s * dy, -s * dx + c * dy, p.z()};
  }
};

// Two-link arm: the elbow on the circle of solutions nearest the pole direction; the wrist on the elbow–hand
// line (a straight wrist: the hand segment continues the forearm). Out-of-reach targets give the straight arm
// pointing at them.
void solve_arm(const Vec3& s, const Vec3& target, const Vec3& pole, double l1, double lfa, double l2, Vec3& elbow,
               Vec3& wrist, Vec3& hand) {
  Vec3 v = target - s;
  double d = v.norm();
  if (d < 1e-9) {
    v = Vec3(0, 0, -1);
    d = 1e-9;
  }
  const Vec3 u = v / d;
  const double dc = std::clamp(d, std::abs(l1 - l2) + 1e-9, l1 + l2 - 1e-12);
  const double a = (l1 * l1 - l2 * l2 + dc * dc) / (2.0 * dc);
  const double r = std::sqrt(std::max(0.0, l1 * l1 - a * a));
  Vec3 p = pole - pole.dot(u) * u;
  if (p.norm() < 1e-9) p = u.unitOrthogonal();
  p.normalize();
  elbow = s + a * u + r * p;
  hand = s + dc * u;
  wrist = elbow + (hand - elbow) * (lfa / l2);
}

Vec3 half_extents(const io::ObjectSpec& o) {
  Vec3 h = 0.5 * o.size;
  if (o.kind == io::ObjectKind::kItem && o.shape == io::ItemShape::kCylinder)
    h = Vec3(o.radius, o.radius, 0.5 * o.height);
  for (int i = 0; i < 3; ++i)
    if (!(h[i] > 0)) h[i] = o.radius > 0 ? o.radius : 0.03;  // a ball or an unsized object
  return h;
}

}  // namespace

const char* to_string(HumanJoint j) noexcept {
  static constexpr const char* kNames[] = {
      "pelvis", "spine",  "neck",  "head",  "shoulder_l", "shoulder_r", "elbow_l", "elbow_r", "wrist_l", "wrist_r",
      "hand_l", "hand_r", "hip_l", "hip_r", "knee_l",     "knee_r",     "ankle_l", "ankle_r", "toe_l",   "toe_r"};
  const int i = static_cast<int>(j);
  return i >= 0 && i < kHumanJointCount ? kNames[i] : "?";
}
const char* to_string(HumanSegment s) noexcept {
  const int i = static_cast<int>(s);
  return i >= 0 && i < kHumanSegmentCount ? kSegments[static_cast<std::size_t>(i)].name : "?";
}

// Proportions from Drillis & Contini (1966) as tabulated in D. A. Winter, "Biomechanics and Motor Control of
// Human Movement", Fig. 4.1, as fractions of standing height H: shoulder 0.818, chin 0.870, hip (greater
// trochanter) 0.530, knee 0.285, ankle 0.039; upper arm 0.186, forearm 0.146, hand 0.108, foot 0.152. The arm
// (shoulder→wrist) comes from AvatarDims::arm_length split 0.186 : 0.146, and shoulder joints sit at
// ±shoulder_width/2. Pelvis (trunk pivot) at 0.56 H, neck base at 0.845 H, head centre at 0.935 H with a
// 0.065 H sphere so that the top of the head is exactly H. Radii are rough body half-breadths.
AvatarGeometry avatar_geometry(const io::AvatarDims& dims) noexcept {
  const double H = dims.height;
  AvatarGeometry g;
  g.height = H;
  g.pelvis_z = 0.56 * H;
  g.hip_z = 0.53 * H;
  g.ankle_z = 0.039 * H;
  g.thigh = g.shank = 0.5 * (g.hip_z - g.ankle_z);
  g.shoulder_above_pelvis = 0.818 * H - g.pelvis_z;
  g.neck_above_pelvis = 0.845 * H - g.pelvis_z;
  g.head_above_pelvis = 0.935 * H - g.pelvis_z;
  g.spine_above_pelvis = 0.72 * H - g.pelvis_z;
  g.hip_half_width = 0.05 * H;
  g.shoulder_half_width = 0.5 * dims.shoulder_width;
  g.upper_arm = dims.arm_length * 0.186 / 0.332;
  g.forearm = dims.arm_length * 0.146 / 0.332;
  auto r = [&](HumanSegment s) -> double& { return g.radius[static_cast<std::size_t>(s)]; };
  r(HumanSegment::kTorso) = 0.07 * H;
  r(HumanSegment::kShoulders) = 0.03 * H;
  r(HumanSegment::kHips) = 0.04 * H;
  r(HumanSegment::kHead) = 0.065 * H;
  r(HumanSegment::kUpperArmL) = r(HumanSegment::kUpperArmR) = 0.026 * H;
  r(HumanSegment::kForearmL) = r(HumanSegment::kForearmR) = 0.02 * H;
  r(HumanSegment::kHandL) = r(HumanSegment::kHandR) = 0.02 * H;
  r(HumanSegment::kThighL) = r(HumanSegment::kThighR) = 0.04 * H;
  r(HumanSegment::kShankL) = r(HumanSegment::kShankR) = 0.03 * H;
  r(HumanSegment::kFootL) = r(HumanSegment::kFootR) = 0.02 * H;
  g.hand = 0.108 * H - r(HumanSegment::kHandR);  // the capsule's cap ends at the fingertips
  g.foot = 0.114 * H;                            // ankle → toe ≈ 3/4 of the foot length
  g.foot_pitch = std::asin(std::clamp((g.ankle_z - r(HumanSegment::kFootR)) / g.foot, -1.0, 1.0));
  return g;
}

Posture posture(const Skeleton& s) noexcept {
  Posture p;
  const Vec3 Z(0, 0, 1);
  const Vec3 z = (s[HumanJoint::kNeck] - s[HumanJoint::kPelvis]).normalized();
  const Vec3 y0 = s[HumanJoint::kHipL] - s[HumanJoint::kHipR];
  const Vec3 y = (y0 - y0.dot(z) * z).normalized();
  const Vec3 x = y.cross(z);
  // World-referenced trunk angles use the horizontal left axis, so a forward bend is not mistaken for a twist.
  const Vec3 yh = Vec3(y0.x(), y0.y(), 0).normalized();
  const Vec3 xh = yh.cross(Z);
  p.trunk_flexion = std::atan2(z.dot(xh), z.dot(Z));
  p.trunk_lateral_bend = std::atan2(z.dot(yh), z.dot(Z));
  for (int k = 0; k < 2; ++k) {
    const Vec3 out = kSideSign[k] * y;
    const Vec3 u = s[kElbow[k]] - s[kShoulder[k]];
    ArmPosture& a = p.arm[static_cast<std::size_t>(k)];
    a.shoulder_flexion = std::atan2(u.dot(x), -u.dot(z));
    a.shoulder_abduction = std::atan2(u.dot(out), -u.dot(z));
    a.elbow_flexion = angle_between(u, s[kWrist[k]] - s[kElbow[k]]);
    const Vec3 th = s[kKnee[k]] - s[kHip[k]];
    p.hip_flexion[static_cast<std::size_t>(k)] = std::atan2(th.dot(x), -th.dot(z));
    p.knee_flexion[static_cast<std::size_t>(k)] = angle_between(th, s[kAnkle[k]] - s[kKnee[k]]);
  }
  return p;
}

// Distance from a capsule to an oriented box. The distance from the segment's point p(s) to the box,
// |p − clamp(p, −h, h)| in the box frame, is convex in s (distance to a convex set, of an affine function), so a
// golden-section search over s ∈ [0, 1] finds its minimum: 60 evaluations shrink the bracket to 3e-13 of the
// segment. Written here rather than with FCL (which has capsule–box distance) because cellmate::sim does not
// link FCL (only planning does) and this is a dozen lines that allocate nothing.
double WatchRegion::capsule_distance(const Vec3& a, const Vec3& b, double r) const noexcept {
  const Vec3 pa = R.transpose() * (a - center), pb = R.transpose() * (b - center);
  const Vec3 h = half.cwiseMax(0.0);
  auto f = [&](double u) {
    const Vec3 p = pa + u * (pb - pa);
    return (p - p.cwiseMax(-h).cwiseMin(h)).norm();
  };
  constexpr double kInvPhi = 0.6180339887498949;
  double lo = 0.0, hi = 1.0;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 60; ++it) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1;
      x1 = hi - kInvPhi * (hi - lo), f1 = f(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2;
      x2 = lo + kInvPhi * (hi - lo), f2 = f(x2);
    }
  }
  const double best = std::min({f1, f2, f(0.0), f(1.0)});
  return best - r;
}

// ---------------------------------------------------------------------------------------------------------------
// Skeleton of a body state

namespace {

// Peak hip swing for the step length, and the gait amplitude k ∈ [0, 1] that keeps hands and pelvis under
// 0.97 cap at walking speed v. Per unit v, with φ̇ = 2πv/S and the ramp's |dw/ds| ≤ 1.5/R:
//   arm swing (hand about the shoulder, arm length L): L·|α̇| ≤ k·B·L·(1.5/R + 2π/S)·v
//   pelvis bob b = L_leg(cos θ − 1), θ = kwA sin φ:  |ḃ| ≤ k·L_leg·A²·(1.5/R + π/S)·v   (k² ≤ k)
// and speeds add at most linearly: |v_hand| ≤ v(1 + kC).
double hip_amplitude(const AvatarGeometry& g) {
  return std::asin(std::min(1.0, kStepLength / (2.0 * (g.thigh + g.shank))));
}
double gait_gain(const AvatarGeometry& g, double v, double cap) {
  if (!(v > 0)) return 0.0;
  const double A = hip_amplitude(g), L = g.thigh + g.shank;
  const double C = kArmSwing * g.arm_reach() * (1.5 / kGaitRamp + 2.0 * kPi / kStride) +
                   L * A * A * (1.5 / kGaitRamp + kPi / kStride);
  return std::clamp((0.97 * cap / v - 1.0) / C, 0.0, 1.0);
}

}  // namespace

void HumanBehaviour::compute_skeleton(const BodyState& st, Skeleton& out) const {
  const AvatarGeometry& g = geo_;
  const Frame f(st.base, st.heading);
  const double A = hip_amplitude(g);
  const double sp = std::sin(st.gait_phase), cp = std::cos(st.gait_phase);
  const double th[2] = {st.gait_k * A * sp, -st.gait_k * A * sp};
  const double kn[2] = {st.gait_k * kKneeSwing * std::max(0.0, cp), st.gait_k * kKneeSwing * std::max(0.0, -cp)};
  // Lower the pelvis so that the straight stance leg keeps its ankle at standing height.
  const double bob = (g.thigh + g.shank) * (std::cos(th[0]) - 1.0);
  const double pz = g.pelvis_z + bob;
  const double sl = std::sin(st.lean), cl = std::cos(st.lean);
  auto trunk = [&](double y, double h) { return f.point(h * sl, y, pz + h * cl); };
  out[HumanJoint::kPelvis] = f.point(0, 0, pz);
  out[HumanJoint::kSpine] = trunk(0, g.spine_above_pelvis);
  out[HumanJoint::kNeck] = trunk(0, g.neck_above_pelvis);
  out[HumanJoint::kHead] = trunk(0, g.head_above_pelvis);
  for (int k = 0; k < 2; ++k) {
    const double side = kSideSign[k];
    const Vec3 hip = f.point(0, side * g.hip_half_width, g.hip_z + bob);
    const Vec3 knee = hip + g.thigh * f.dir(std::sin(th[k]), 0, -std::cos(th[k]));
    const Vec3 ankle = knee + g.shank * f.dir(std::sin(th[k] - kn[k]), 0, -std::cos(th[k] - kn[k]));
    out[kHip[k]] = hip;
    out[kKnee[k]] = knee;
    out[kAnkle[k]] = ankle;
    out[kToe[k]] = ankle + g.foot * f.dir(std::cos(g.foot_pitch), 0, -std::sin(g.foot_pitch));

    const Vec3 sh = trunk(side * g.shoulder_half_width, g.shoulder_above_pelvis);
    out[kShoulder[k]] = sh;
    const ArmState& arm = st.arm[static_cast<std::size_t>(k)];
    if (arm.mode == ArmMode::kRest) {
      // Hanging (world vertical), swinging opposite to the same-side leg.
      const double alpha = -side * st.gait_k * kArmSwing * sp;
      const Vec3 dir = f.dir(std::sin(alpha), 0, -std::cos(alpha));
      out[kElbow[k]] = sh + g.upper_arm * dir;
      out[kWrist[k]] = sh + (g.upper_arm + g.forearm) * dir;
      out[kHand[k]] = sh + g.arm_reach() * dir;
    } else {
      const Vec3 target = arm.mode == ArmMode::kWorld ? arm.p : f.point(arm.p.x(), arm.p.y(), arm.p.z());
      // Elbow pole: down, out and a little back, like a relaxed arm.
      const Vec3 pole = f.dir(-0.2, 0.6 * side, 0) + Vec3(0, 0, -1);
      solve_arm(sh, target, pole, g.upper_arm, g.forearm, g.forearm + g.hand, out[kElbow[k]], out[kWrist[k]],
                out[kHand[k]]);
    }
  }
}

Vec3 HumanBehaviour::rest_hand(const BodyState& s, int arm) const {
  const Frame f(s.base, s.heading);
  const double h = geo_.shoulder_above_pelvis;
  return f.point(h * std::sin(s.lean), kSideSign[arm] * geo_.shoulder_half_width,
                 geo_.pelvis_z + h * std::cos(s.lean) - geo_.arm_reach());
}

// Carry pose: hand in front of the belly, slightly inside the shoulder, so a carried item clears the legs.
Vec3 HumanBehaviour::carry_local(int arm) const {
  return {0.40 * geo_.height / 1.75, 0.6 * kSideSign[arm] * geo_.shoulder_half_width, geo_.pelvis_z + 0.10};
}

// ---------------------------------------------------------------------------------------------------------------
// MJCF, binding, appearance

std::string human_mjcf(const io::HumanSpec& spec, const std::string& prefix) {
  auto made = HumanBehaviour::create(io::HumanSpec{spec.id, spec.start, spec.avatar, {}, {}}, io::Scenario{}, 0);
  Skeleton sk;
  AvatarGeometry g = avatar_geometry(spec.avatar);
  if (made.ok()) {
    sk = made->skeleton();
  } else {  // implausible dimensions: still emit a valid document (bind/create report the problem)
    for (auto& p : sk.p) p = Vec3::Zero();
  }
  // 9 digits: the avatar's start pose is rewritten every step, its geometry needs no more (and keeping 9 keeps the
  // generated model, hence every episode, as it was).
  constexpr int kDigits = 9;
  using mjcf_text::num;
  std::ostringstream out;
  for (int i = 0; i < kHumanSegmentCount; ++i) {
    const SegmentDef& s = kSegments[static_cast<std::size_t>(i)];
    const Vec3 a = sk[s.a], b = sk[s.b];
    const double r = g.radius[static_cast<std::size_t>(i)];
    Vec3 pos = 0.5 * (a + b);
    Quat q = Quat::Identity();
    double half = 0.5 * (b - a).norm();
    if (s.a != s.b && half > 1e-9) q = Quat::FromTwoVectors(Vec3::UnitZ(), b - a);
    const char* rgba = s.skin == 1 ? "0.86 0.67 0.55 1" : (s.skin == 2 ? "0.12 0.12 0.12 1" : "0.22 0.32 0.52 1");
    const std::string name = mjcf_text::xml_escape(prefix + s.name);
    out << "<body name=\"" << name << "\" mocap=\"true\" pos=\"" << mjcf_text::vec(pos, kDigits) << "\" quat=\""
        << mjcf_text::quat(q, kDigits) << "\">\n  <geom name=\"" << name << "_geom\" ";
    if (s.a == s.b)
      out << "type=\"sphere\" size=\"" << num(r, kDigits) << "\"";
    else
      out << "type=\"capsule\" size=\"" << num(r, kDigits) << " " << num(std::max(half, 1e-6), kDigits) << "\"";
    out << " contype=\"1\" conaffinity=\"1\" rgba=\"" << rgba << "\"/>\n</body>\n";
  }
  return out.str();
}

Result<HumanBinding> bind_human(const mjModel* m, const std::string& prefix) {
  if (m == nullptr) return make_error(ErrorCode::kInvalidArgument, "bind_human: null model");
  HumanBinding b;
  for (int i = 0; i < kHumanSegmentCount; ++i) {
    const std::string name = prefix + kSegments[static_cast<std::size_t>(i)].name;
    const int body = mj_name2id(m, mjOBJ_BODY, name.c_str());
    if (body < 0) return make_error(ErrorCode::kNotFound, "bind_human: no body '" + name + "' in the model");
    if (m->body_mocapid[body] < 0)
      return make_error(ErrorCode::kInvalidModel, "bind_human: body '" + name + "' is not a mocap body");
    if (m->body_geomnum[body] < 1)
      return make_error(ErrorCode::kInvalidModel, "bind_human: body '" + name + "' has no geom");
    const auto k = static_cast<std::size_t>(i);
    b.body[k] = body;
    b.mocap[k] = m->body_mocapid[body];
    b.geom[k] = m->body_geomadr[body];
  }
  return b;
}

void human_appearance(const mjModel* m, const HumanBinding& b, SceneAppearance& app, float glove_albedo) {
  if (m == nullptr) return;
  if (app.geoms.size() < static_cast<std::size_t>(m->ngeom)) app.geoms.resize(static_cast<std::size_t>(m->ngeom));
  for (int i = 0; i < kHumanSegmentCount; ++i) {
    const int g = b.geom[static_cast<std::size_t>(i)];
    if (g < 0 || g >= m->ngeom) continue;
    GeomAppearance& a = app.geoms[static_cast<std::size_t>(g)];
    switch (kSegments[static_cast<std::size_t>(i)].skin) {
      case 1:
        a.temperature_C = 34.0f, a.albedo = 0.45f;
        break;  // skin surface, indoors
      case 2:
        a.temperature_C = 28.0f, a.albedo = 0.10f;
        break;  // shoes
      default:
        a.temperature_C = 30.0f, a.albedo = 0.25f;
        break;  // workwear over skin
    }
    if (i == static_cast<int>(HumanSegment::kHandL) || i == static_cast<int>(HumanSegment::kHandR))
      a.albedo = glove_albedo;
    a.visible = true;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Construction and binding

namespace {

bool needs_object(ActionType a) {
  switch (a) {
    case ActionType::kPickPlace:
    case ActionType::kRemoveItem:
    case ActionType::kPushBox:
    case ActionType::kRotateBox:
    case ActionType::kInsertBall:
    case ActionType::kHandNear:
    case ActionType::kWaitStill:
    case ActionType::kGuide:
      return true;
    default:
      return false;
  }
}
bool needs_target(ActionType a) {
  return a == ActionType::kWalkTo || a == ActionType::kReach || a == ActionType::kPickPlace ||
         a == ActionType::kInsertBall;
}

}  // namespace

Result<HumanBehaviour> HumanBehaviour::create(const io::HumanSpec& spec, const io::Scenario& scenario,
                                              std::uint64_t seed) {
  const std::string who = "human '" + spec.id + "'";
  auto bad = [&](const std::string& msg) { return make_error(ErrorCode::kInvalidArgument, who + ": " + msg); };
  const io::AvatarDims& dm = spec.avatar;
  if (!(dm.height >= 1.0 && dm.height <= 2.5)) return bad("avatar height must be in [1, 2.5] m");
  if (!(dm.shoulder_width >= 0.15 * dm.height && dm.shoulder_width <= 0.4 * dm.height))
    return bad("avatar shoulder_width must be in [0.15, 0.4] × height");
  if (!(dm.arm_length >= 0.25 * dm.height && dm.arm_length <= 0.55 * dm.height))
    return bad("avatar arm_length must be in [0.25, 0.55] × height");
  if (!finite(spec.start.xyz) || !finite(spec.start.rpy)) return bad("start pose must be finite");

  HumanBehaviour h;
  h.spec_ = spec;
  h.geo_ = avatar_geometry(dm);
  h.zones_ = scenario.zones;
  h.in_zone_.assign(h.zones_.size(), 0);
  // Every open box may contain items: remember them all for lift heights.
  auto object_index = [&](const std::string& id, bool free) -> int {
    for (std::size_t i = 0; i < h.objects_.size(); ++i)
      if (h.objects_[i].id == id) {
        h.objects_[i].needs_free = h.objects_[i].needs_free || free;
        return static_cast<int>(i);
      }
    for (const io::ObjectSpec& o : scenario.objects)
      if (o.id == id) {
        ObjectRef r;
        r.id = id;
        r.kind = o.kind;
        r.half = half_extents(o);
        r.wall = o.kind == io::ObjectKind::kBox ? o.wall_thickness : 0.0;
        r.needs_free = free;
        h.objects_.push_back(r);
        return static_cast<int>(h.objects_.size()) - 1;
      }
    return -1;
  };
  for (const io::ObjectSpec& o : scenario.objects)
    if (o.kind == io::ObjectKind::kBox) h.boxes_.push_back(object_index(o.id, false));
  // free_spot placing looks at every item (which places are taken), push_box at those where the hand comes down.
  const bool free_spots = std::any_of(spec.script.begin(), spec.script.end(), [](const io::HumanAction& a) {
    return a.place == io::PlaceMode::kFreeSpot || a.type == ActionType::kPushBox;
  });
  if (free_spots)
    for (const io::ObjectSpec& o : scenario.objects)
      if (o.kind == io::ObjectKind::kItem) h.items_.push_back(object_index(o.id, false));
  const io::CoworkerRandomization& cr = spec.randomize;
  if (!std::isfinite(cr.at_jitter_s) || cr.at_jitter_s < 0 || !(cr.duration_jitter >= 0 && cr.duration_jitter <= 0.9) ||
      !(cr.skip_probability >= 0 && cr.skip_probability <= 1) ||
      !(cr.place_jitter_m >= 0 && cr.place_jitter_m <= 0.1) || cr.place_choices < 1 ||
      !(cr.push_jitter >= 0 && cr.push_jitter <= 0.9) || !(cr.rotate_jitter >= 0 && cr.rotate_jitter <= 0.9))
    return bad("randomize: ranges out of bounds (docs/scenario_reference.md, human randomize)");
  // Furniture footprints in the world (through the parent chain; the parser rejects cycles, the depth guard is for
  // safety).
  for (const io::ObjectSpec& o : scenario.objects) {
    if (o.kind != io::ObjectKind::kTable && o.kind != io::ObjectKind::kConveyor) continue;
    Iso3 T = pose_from_xyz_rpy(o.pose.xyz, o.pose.rpy);
    const io::ObjectSpec* cur = &o;
    for (int depth = 0; depth < 16 && !cur->parent.empty(); ++depth) {
      const io::ObjectSpec* up = nullptr;
      for (const io::ObjectSpec& q : scenario.objects)
        if (q.id == cur->parent) up = &q;
      if (up == nullptr) break;
      T = pose_from_xyz_rpy(up->pose.xyz, up->pose.rpy) * T;
      cur = up;
    }
    Footprint f;
    f.centre = T.translation().head<2>();
    f.yaw = std::atan2(T.linear()(1, 0), T.linear()(0, 0));
    f.half = 0.5 * o.size.head<2>();
    if (f.half.allFinite() && f.half.minCoeff() > 0) h.furniture_.push_back(f);
  }

  Rng rng(seed);
  Rng cw = Rng(seed).fork(1);  // human.randomize: its own stream, so the per-action draws above stay as they were
  const double on = cr.enabled ? 1.0 : 0.0;
  const std::size_t n = spec.script.size();
  for (std::size_t i = 0; i < n; ++i) {
    const io::HumanAction& a = spec.script[i];
    const std::string where = "script[" + std::to_string(i) + "] (" + io::to_string(a.type) + "): ";
    // Five draws per action whatever it uses, so editing one action's randomization leaves the others alone.
    const double u_start = rng.uniform(-1.0, 1.0);
    const Vec3 u_pos(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
    const double u_speed = rng.uniform();
    // Eight human.randomize draws per action, whatever it uses.
    const double c_at = cw.uniform(-1.0, 1.0), c_dur = cw.uniform(-1.0, 1.0), c_skip = cw.uniform();
    const Vec2 c_place(cw.uniform(-1.0, 1.0), cw.uniform(-1.0, 1.0));
    const double c_choice = cw.uniform(), c_push = cw.uniform(-1.0, 1.0), c_rot = cw.uniform(-1.0, 1.0);

    const io::Randomization& rz = a.randomize;
    if (!std::isfinite(a.start_s) || !(a.duration_s >= 0) || !std::isfinite(a.duration_s))
      return bad(where + "start and duration must be finite, duration >= 0");
    if (!(a.speed > 0) || !std::isfinite(a.speed)) return bad(where + "speed must be > 0");
    if (!(rz.start_jitter_s >= 0) || !(rz.position_jitter_m >= 0) || !std::isfinite(rz.start_jitter_s) ||
        !std::isfinite(rz.position_jitter_m) || !std::isfinite(rz.speed_min) || !std::isfinite(rz.speed_max) ||
        rz.speed_min < 0 || rz.speed_max < rz.speed_min)
      return bad(where + "randomize values must be finite, >= 0, speed_min <= speed_max");
    if (a.target && !finite(*a.target)) return bad(where + "target must be finite");
    if (!finite(a.displacement) || !std::isfinite(a.angle) || !(a.distance >= 0) || !std::isfinite(a.distance))
      return bad(where + "displacement, angle and distance must be finite (distance >= 0)");
    if (a.hand != "left" && a.hand != "right")
      return bad(where + "hand must be 'left' or 'right', got '" + a.hand + "'");
    if (needs_target(a.type) && !a.target) return bad(where + "needs a target");
    if (a.type == ActionType::kWaitClear) {
      if (a.object.empty() == !a.target) return bad(where + "needs an object or a target to watch (one of them)");
      if (!(a.timeout_s > 0) || !std::isfinite(a.timeout_s)) return bad(where + "timeout must be finite and > 0");
    }

    if (a.type == ActionType::kWaitStill && (!(a.timeout_s > 0) || !std::isfinite(a.timeout_s)))
      return bad(where + "timeout must be finite and > 0");
    if (a.type == ActionType::kGuide) {
      const io::ObjectSpec* rig = nullptr;
      for (const io::ObjectSpec& o : scenario.objects)
        if (o.id == a.object && o.kind == io::ObjectKind::kRzeppaRig) rig = &o;
      if (rig == nullptr) return bad(where + "needs a rzeppa_rig object");
      if (!(a.from < 0 && a.to > 0) || a.passes < 1 || a.passes > kGuideMaxLegs - 2)
        return bad(where + "needs from < 0 < to and 1 <= passes <= 20");
      h.has_rig_ = true;
      h.rig_W_T_S_ = pose_from_xyz_rpy(rig->pose.xyz, rig->pose.rpy);
      h.rig_R_ = rig->rzeppa.radius;
      h.rig_grip_ = rig->rzeppa.grip;
    }
    int obj = -1, zone = -1;
    if (needs_object(a.type) || (a.type == ActionType::kWaitClear && !a.object.empty())) {
      if (a.object.empty()) return bad(where + "needs an object");
      const bool free = a.type != ActionType::kHandNear && a.type != ActionType::kWaitClear &&
                        a.type != ActionType::kWaitStill && a.type != ActionType::kGuide;
      obj = object_index(a.object, free);
      if (obj < 0) return bad(where + "object '" + a.object + "' is not in the scenario");
      h.objects_[static_cast<std::size_t>(obj)].used = true;
    }
    if (a.type == ActionType::kEnterZone || a.type == ActionType::kLeaveZone) {
      for (std::size_t z = 0; z < h.zones_.size(); ++z)
        if (h.zones_[z].id == a.zone) zone = static_cast<int>(z);
      if (zone < 0) return bad(where + "zone '" + a.zone + "' is not in the scenario");
    }

    TimelineEntry e;
    e.type = a.type;
    if (a.place == io::PlaceMode::kFreeSpot && (a.type != ActionType::kPickPlace || a.relative_to.empty()))
      return bad(where + "place: free_spot needs a pick_place relative_to a box");
    if (a.start_s >= 0) {
      e.start_s = std::max(0.0, a.start_s + rz.start_jitter_s * u_start + on * cr.at_jitter_s * c_at);
    } else {
      e.start_s = -1.0;
      e.delay_s = std::max(0.0, rz.start_jitter_s * u_start);
    }
    e.speed = rz.speed_max > 0 ? rz.speed_min + (rz.speed_max - rz.speed_min) * u_speed : a.speed;
    e.speed = std::clamp(e.speed, 1e-3, kDefaultCap);
    std::optional<Vec3> tgt = a.target;
    if (a.type == ActionType::kEnterZone) tgt = h.zones_[static_cast<std::size_t>(zone)].center;
    if (tgt) {
      e.target = *tgt + rz.position_jitter_m * u_pos;
      if (a.type == ActionType::kWalkTo || a.type == ActionType::kEnterZone) e.target->z() = 0.0;
    }
    e.duration_s = a.duration_s * (1.0 + on * cr.duration_jitter * c_dur);
    e.displacement = a.displacement * (1.0 + on * cr.push_jitter * c_push);
    e.angle = a.angle * (1.0 + on * cr.rotate_jitter * c_rot);
    if (a.type == ActionType::kPickPlace) {
      e.skipped = c_skip < on * cr.skip_probability;
      e.place_jitter = on * cr.place_jitter_m * c_place;
      e.place_u = c_choice;
      // A target place moves by the jitter; a free spot's jitter is applied to the chosen place (free_spot()).
      if (e.target && a.place == io::PlaceMode::kTarget) e.target->head<2>() += e.place_jitter;
    }
    if (!a.relative_to.empty()) {
      e.target_frame = object_index(a.relative_to, false);
      if (e.target_frame < 0) return bad(where + "relative_to object '" + a.relative_to + "' is not in the scenario");
      h.objects_[static_cast<std::size_t>(e.target_frame)].used = true;
      if (a.place == io::PlaceMode::kFreeSpot &&
          h.objects_[static_cast<std::size_t>(e.target_frame)].kind != io::ObjectKind::kBox)
        return bad(where + "place: free_spot needs relative_to a box, '" + a.relative_to + "' is not one");
    }
    h.timeline_.push_back(e);
    h.action_object_.push_back(obj);
    h.action_zone_.push_back(zone);
    std::string label = io::to_string(a.type);
    if (obj >= 0) label += " " + a.object;
    if (zone >= 0) label += " " + a.zone;
    h.labels_.push_back(label);
  }
  // Which item each pick_place takes: the script's items dealt in a random order (Fisher–Yates), after every
  // per-action draw.
  std::vector<std::size_t> picks;
  for (std::size_t i = 0; i < n; ++i)
    if (spec.script[i].type == ActionType::kPickPlace) picks.push_back(i);
  if (cr.enabled && cr.shuffle_items && picks.size() > 1) {
    for (std::size_t k = picks.size() - 1; k > 0; --k) {
      const auto j = static_cast<std::size_t>(cw.uniform_int(0, static_cast<std::int64_t>(k)));
      std::swap(h.action_object_[picks[k]], h.action_object_[picks[j]]);
    }
    for (std::size_t i : picks)
      h.labels_[i] = std::string("pick_place ") + h.objects_[static_cast<std::size_t>(h.action_object_[i])].id;
  }
  // guide: wobble and tremor phases from their own fork (the draws above stay as they were without a guide).
  Rng gr = Rng(seed).fork(2);
  for (std::size_t i = 0; i < n; ++i)
    if (spec.script[i].type == ActionType::kGuide)
      for (double& ph : h.timeline_[i].guide_phase) ph = gr.uniform(0.0, 2.0 * kPi);
  h.actual_start_.assign(n, kNaN);
  h.actual_end_.assign(n, kNaN);

  // Events: a fixed pool of strings with reserved capacity; texts are truncated to it, so update() never
  // allocates. Zone crossings are the only unbounded source; beyond the pool events are counted as dropped.
  h.events_.resize(64 + 8 * n);
  for (HumanEvent& e : h.events_) e.what.reserve(127);

  h.st_.base = spec.start.xyz.head<2>();
  h.st_.heading = spec.start.rpy.z();
  h.plan_ = h.st_;
  h.compute_skeleton(h.st_, h.skel_);
  h.set_state_text("waiting");
  return h;
}

Status HumanBehaviour::bind(const mjModel* m, const std::string& prefix) {
  auto hb = bind_human(m, prefix);
  if (!hb) return hb.error();
  binding_ = *hb;
  for (ObjectRef& o : objects_) {
    o.body = mj_name2id(m, mjOBJ_BODY, o.id.c_str());
    if (o.kind == io::ObjectKind::kRzeppaRig)  // watched by its housing, the part the robot moves
      o.body = mj_name2id(m, mjOBJ_BODY, (o.id + "_housing").c_str());
    if (o.body < 0) {
      if (!o.used && (o.kind == io::ObjectKind::kBox || o.kind == io::ObjectKind::kItem))
        continue;  // container list or free_spot occupancy only
      return make_error(ErrorCode::kNotFound, "human '" + spec_.id + "': object '" + o.id +
                                                  "' used by the script is not a body in the MuJoCo model");
    }
    const int jn = m->body_jntnum[o.body], ja = m->body_jntadr[o.body];
    if (jn >= 1 && m->jnt_type[ja] == mjJNT_FREE) {
      o.qpos = m->jnt_qposadr[ja];
      o.dof = m->jnt_dofadr[ja];
    } else if (o.needs_free) {
      return make_error(ErrorCode::kInvalidModel, "human '" + spec_.id + "': object '" + o.id +
                                                      "' must be a free body (free joint) to be carried or pushed");
    }
  }
  model_ = m;
  bound_ = true;
  return {};
}

// ---------------------------------------------------------------------------------------------------------------
// Runtime helpers

void HumanBehaviour::set_speed_override(double v) noexcept { override_ = (v > 0 && std::isfinite(v)) ? v : 0.0; }
double HumanBehaviour::max_speed() const noexcept { return override_ > 0 ? override_ : kDefaultCap; }
double HumanBehaviour::speed_of(double requested) const noexcept {
  return override_ > 0 ? override_ : std::clamp(requested, 1e-3, kDefaultCap);
}

std::optional<io::ActionType> HumanBehaviour::current_action_type() const noexcept {
  if (current_ < 0 || finished()) return std::nullopt;
  return timeline_[static_cast<std::size_t>(current_)].type;
}

bool HumanBehaviour::in_zone(std::string_view id) const noexcept {
  for (std::size_t i = 0; i < zones_.size(); ++i)
    if (zones_[i].id == id) return in_zone_[i] != 0;
  return false;
}

std::string_view HumanBehaviour::carried_id() const noexcept {
  return carry_object_ >= 0 ? std::string_view(objects_[static_cast<std::size_t>(carry_object_)].id)
                            : std::string_view();
}
std::string_view HumanBehaviour::action_object(int i) const noexcept {
  if (i < 0 || i >= static_cast<int>(action_object_.size())) return {};
  const int o = action_object_[static_cast<std::size_t>(i)];
  return o >= 0 ? std::string_view(objects_[static_cast<std::size_t>(o)].id) : std::string_view();
}
int HumanBehaviour::object_index(std::string_view id) const noexcept {
  for (std::size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i].id == id) return static_cast<int>(i);
  return -1;
}

// See FreeSpot (human.hpp) for the rule. Fixed-size scratch arrays: this runs inside update() (planning).
FreeSpot HumanBehaviour::free_spot(int box, int item, const Vec2& preferred, double u, const Vec2& jitter,
                                   const mjData* d) const noexcept {
  FreeSpot fs;
  const int nobj = static_cast<int>(objects_.size());
  if (d == nullptr || box < 0 || box >= nobj || item < 0 || item >= nobj) return fs;
  const ObjectRef& b = objects_[static_cast<std::size_t>(box)];
  const ObjectRef& it = objects_[static_cast<std::size_t>(item)];
  if (b.body < 0 || it.body < 0) return fs;
  constexpr double kTakenSlack = 0.005, kKeep = 0.002;
  const Vec3 c = object_pos(box, d);
  const Mat3 R = object_rot(box, d);
  const double r = std::max(it.half.x(), it.half.y()), dia = 2.0 * r;
  const Vec2 inner = 2.0 * (b.half.head<2>() - Vec2::Constant(b.wall));
  if (!(dia > 0) || !(inner.minCoeff() > 0)) return fs;
  const int nx = static_cast<int>(std::floor(inner.x() / dia)), ny = static_cast<int>(std::floor(inner.y() / dia));
  if (nx < 1 || ny < 1) return fs;
  fs.total = nx * ny;
  struct Occ {
    Vec2 p;
    double r;
  };
  std::array<Occ, 128> occ{};
  int no = 0;
  for (int k : items_) {
    if (k == item || no >= static_cast<int>(occ.size())) continue;
    const ObjectRef& o = objects_[static_cast<std::size_t>(k)];
    if (o.body < 0) continue;
    const Vec3 l = R.transpose() * (object_pos(k, d) - c);
    if (std::abs(l.x()) > b.half.x() || std::abs(l.y()) > b.half.y() || l.z() < -b.half.z() - 0.01 ||
        l.z() > b.half.z() + 0.3)
      continue;
    occ[static_cast<std::size_t>(no++)] = {l.head<2>(), std::max(o.half.x(), o.half.y())};
  }
  const Vec2 first(-0.5 * inner.x() + 0.5 * (inner.x() - nx * dia) + r,
                   -0.5 * inner.y() + 0.5 * (inner.y() - ny * dia) + r);
  auto lattice = [&](int ix, int iy) { return Vec2(first.x() + ix * dia, first.y() + iy * dia); };
  struct Cand {
    double dist;
    int ix, iy;
  };
  std::array<Cand, 256> cand{};
  int nc = 0;
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      const Vec2 p = lattice(ix, iy);
      bool taken = false;
      for (int k = 0; k < no && !taken; ++k)
        taken = (p - occ[static_cast<std::size_t>(k)].p).norm() < r + occ[static_cast<std::size_t>(k)].r - kTakenSlack;
      if (!taken && nc < static_cast<int>(cand.size()))
        cand[static_cast<std::size_t>(nc++)] = {(p - preferred).norm(), ix, iy};
    }
  fs.free = nc;
  if (nc == 0) {
    // No lattice place free: where a shell still fits as the box is (5 mm steps, clear of every item and wall by
    // kKeep) — a person puts it into the room there is, which after the robot's off-lattice places is often not a
    // lattice place. One of the `choices` nearest such points to the preferred one (each at least r from the others).
    const Vec2 lim0 = (0.5 * inner - Vec2::Constant(r + kKeep)).cwiseMax(0.0);
    std::array<Vec2, 8> fit{};
    std::array<double, 8> fit_d{};
    int nf = 0;
    const int max_fit = std::min(spec_.randomize.enabled ? spec_.randomize.place_choices : 1, int(fit.size()));
    for (double x = -lim0.x(); x <= lim0.x() + 1e-9; x += 0.005)
      for (double y = -lim0.y(); y <= lim0.y() + 1e-9; y += 0.005) {
        const Vec2 q(x, y);
        bool fits = true;
        for (int k = 0; k < no && fits; ++k)
          fits = (q - occ[static_cast<std::size_t>(k)].p).norm() >= r + occ[static_cast<std::size_t>(k)].r + kKeep;
        if (!fits) continue;
        const double dq = (q - preferred).norm();
        // Keep the max_fit nearest, mutually at least r apart (distinct places, not one place's neighbours).
        int clash = -1;
        for (int k = 0; k < nf; ++k)
          if ((fit[std::size_t(k)] - q).norm() < r) clash = k;
        if (clash >= 0) {
          if (dq < fit_d[std::size_t(clash)]) fit[std::size_t(clash)] = q, fit_d[std::size_t(clash)] = dq;
          continue;
        }
        if (nf < max_fit) {
          fit[std::size_t(nf)] = q, fit_d[std::size_t(nf)] = dq, ++nf;
          continue;
        }
        int worst = 0;
        for (int k = 1; k < nf; ++k)
          if (fit_d[std::size_t(k)] > fit_d[std::size_t(worst)]) worst = k;
        if (dq < fit_d[std::size_t(worst)]) fit[std::size_t(worst)] = q, fit_d[std::size_t(worst)] = dq;
      }
    if (nf > 0) {                   // fs.ix, fs.iy: the nearest lattice indices
      for (int i = 1; i < nf; ++i)  // nearest first (insertion sort of ≤ 8)
        for (int k = i; k > 0 && fit_d[std::size_t(k)] < fit_d[std::size_t(k - 1)]; --k) {
          std::swap(fit_d[std::size_t(k)], fit_d[std::size_t(k - 1)]);
          std::swap(fit[std::size_t(k)], fit[std::size_t(k - 1)]);
        }
      const int pick = std::clamp(static_cast<int>(std::floor(u * nf)), 0, nf - 1);
      const Vec2 q = fit[std::size_t(pick)];
      fs.found = true;
      fs.free = std::max(fs.free, nf);
      fs.local = Vec3(q.x(), q.y(), 0.0);
      fs.ix = int(std::lround((q.x() - first.x()) / dia)), fs.iy = int(std::lround((q.y() - first.y()) / dia));
      return fs;
    }
    return fs;
  }
  std::sort(cand.begin(), cand.begin() + nc, [](const Cand& a, const Cand& b2) {
    return a.dist != b2.dist ? a.dist < b2.dist : (a.ix != b2.ix ? a.ix < b2.ix : a.iy < b2.iy);
  });
  const int choices = std::min(spec_.randomize.enabled ? spec_.randomize.place_choices : 1, nc);
  const int pick = std::clamp(static_cast<int>(std::floor(u * choices)), 0, choices - 1);
  const Cand& ch = cand[static_cast<std::size_t>(pick)];
  const Vec2 home = lattice(ch.ix, ch.iy);
  Vec2 p = home + jitter;
  const Vec2 lim = (0.5 * inner - Vec2::Constant(r + kKeep)).cwiseMax(0.0);
  for (int pass = 0; pass < 3; ++pass) {
    for (int k = 0; k < no; ++k) {
      const Occ& o = occ[static_cast<std::size_t>(k)];
      Vec2 away = p - o.p;
      const double dist = away.norm();
      const double overlap = r + o.r + kKeep - dist;
      if (overlap <= 0) continue;
      away = dist > 1e-9 ? Vec2(away / dist) : Vec2((home - o.p).normalized());
      p += overlap * away;
    }
    p = p.cwiseMax(-lim).cwiseMin(lim);
  }
  if (spec_.place_slide) {
    // Slid to contact (seed 000 §2): towards the nearest neighbour or wall along ±x or ±y, then along the other axis
    // to the nearest there; each slide stops kKeep short of what it meets.
    const auto travel = [&](const Vec2& e) {
      double t = e.x() != 0 ? lim.x() - e.x() * p.x() : lim.y() - e.y() * p.y();  // to the wall
      for (int k = 0; k < no; ++k) {
        const Occ& o = occ[static_cast<std::size_t>(k)];
        const Vec2 rel = o.p - p;
        const double along = rel.dot(e), reach = r + o.r + kKeep;
        const double side2 = rel.squaredNorm() - along * along;
        if (along <= 0 || side2 >= reach * reach) continue;
        t = std::min(t, along - std::sqrt(reach * reach - side2));
      }
      return std::max(t, 0.0);
    };
    const std::array<Vec2, 4> dirs{Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1), Vec2(0, -1)};
    int first = 0;
    for (int i = 1; i < 4; ++i)
      if (travel(dirs[std::size_t(i)]) < travel(dirs[std::size_t(first)])) first = i;
    p += travel(dirs[std::size_t(first)]) * dirs[std::size_t(first)];
    const int a = first < 2 ? 2 : 0;  // the other axis
    const int second = travel(dirs[std::size_t(a)]) <= travel(dirs[std::size_t(a + 1)]) ? a : a + 1;
    p += travel(dirs[std::size_t(second)]) * dirs[std::size_t(second)];
  }
  fs.found = true;
  fs.local = Vec3(p.x(), p.y(), 0.0);
  fs.ix = ch.ix;
  fs.iy = ch.iy;
  return fs;
}

Vec3 HumanBehaviour::object_pos(int obj, const mjData* d) const {
  const int b = objects_[static_cast<std::size_t>(obj)].body;
  return Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
}
Mat3 HumanBehaviour::object_rot(int obj, const mjData* d) const {
  const int b = objects_[static_cast<std::size_t>(obj)].body;
  const mjtNum* q = d->xquat + 4 * b;
  return Quat(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

void HumanBehaviour::add_event(double t, const char* a, const char* b) {
  if (n_events_ >= events_.size()) {
    ++events_dropped_;
    return;
  }
  char buf[128];
  const int len = std::snprintf(buf, sizeof buf, "%s%s", a, b);
  HumanEvent& e = events_[n_events_++];
  e.t = t;
  e.what.assign(buf, static_cast<std::size_t>(std::clamp(len, 0, static_cast<int>(sizeof buf) - 1)));
}

void HumanBehaviour::set_state_text(const char* phase_label) {
  if (current_ >= 0 && current_ < static_cast<int>(labels_.size()))
    std::snprintf(state_.data(), state_.size(), "%d %s: %s", current_,
                  labels_[static_cast<std::size_t>(current_)].c_str(), phase_label);
  else
    std::snprintf(state_.data(), state_.size(), "%s", phase_label);
}

// ---------------------------------------------------------------------------------------------------------------
// Planning: phases are appended to the queue and plan_ advanced to each phase's end state.

void HumanBehaviour::push(const Phase& ph) {
  if (q_size_ >= kQueue) return;  // cannot happen: a stage queues at most 6 phases
  queue_[static_cast<std::size_t>((q_head_ + q_size_) % kQueue)] = ph;
  ++q_size_;
}

void HumanBehaviour::push_hold(double dur, const char* label) {
  Phase ph;
  ph.kind = PhaseKind::kHold;
  ph.dur = std::max(0.0, dur);
  ph.label = label;
  push(ph);
}

void HumanBehaviour::push_stow(const char* label) {
  const bool any_world = plan_.arm[0].mode == ArmMode::kWorld || plan_.arm[1].mode == ArmMode::kWorld;
  if (!any_world && std::abs(plan_.lean) < 1e-9) return;
  Skeleton sk;
  compute_skeleton(plan_, sk);
  if (any_world) {
    // Hands leave upwards first, so they come out of a box instead of sweeping through its walls.
    Phase up;
    up.kind = PhaseKind::kHand;
    up.label = label;
    up.lean1 = plan_.lean;
    for (int k = 0; k < 2; ++k) {
      if (plan_.arm[static_cast<std::size_t>(k)].mode != ArmMode::kWorld) continue;
      ArmMove& mv = up.arm[static_cast<std::size_t>(k)];
      mv.active = true;
      mv.end_mode = ArmMode::kWorld;
      mv.to = sk[kHand[k]] + Vec3(0, 0, kApproachHeight);
      plan_.arm[static_cast<std::size_t>(k)].p = mv.to;
    }
    up.dur = std::max(kMinHandTime, kMinJerkPeak * kApproachHeight / speed_of(kStepSpeed));
    push(up);
    compute_skeleton(plan_, sk);
  }
  BodyState upright = plan_;
  upright.lean = 0.0;
  upright.gait_k = 0.0;
  const Frame f(plan_.base, plan_.heading);
  Phase ph;
  ph.kind = PhaseKind::kHand;
  ph.label = label;
  double dist = 0.0;
  for (int k = 0; k < 2; ++k) {
    ArmState& a = plan_.arm[static_cast<std::size_t>(k)];
    if (a.mode != ArmMode::kWorld) continue;
    ArmMove& mv = ph.arm[static_cast<std::size_t>(k)];
    mv.active = true;
    if (carry_object_ >= 0 && carry_arm_ == k) {
      mv.end_mode = ArmMode::kBody;
      mv.end_local = carry_local(k);
      mv.to = f.point(mv.end_local.x(), mv.end_local.y(), mv.end_local.z());
      a.mode = ArmMode::kBody;
      a.p = mv.end_local;
    } else {
      mv.end_mode = ArmMode::kRest;
      mv.to = rest_hand(upright, k);
      a.mode = ArmMode::kRest;
    }
    dist = std::max(dist, kMinJerkPeak * (mv.to - sk[kHand[k]]).norm());
  }
  const double v = speed_of(kStepSpeed);
  ph.dur = std::max(
      {kMinHandTime, dist / v, kMinJerkPeak * std::abs(plan_.lean) * geo_.shoulder_above_pelvis / (0.9 * max_speed())});
  ph.lean1 = 0.0;
  plan_.lean = 0.0;
  push(ph);
}

void HumanBehaviour::push_turn(double psi, const char* label) {
  const double delta = wrap_angle(psi - plan_.heading);
  if (std::abs(delta) < 0.02) return;
  Skeleton sk;
  compute_skeleton(plan_, sk);
  double r = 0.05;
  for (int k = 0; k < 2; ++k) r = std::max(r, (sk[kHand[k]].head<2>() - plan_.base).norm());
  const double omega = std::min(kTurnRate, 0.9 * max_speed() / r);
  Phase ph;
  ph.kind = PhaseKind::kTurn;
  ph.dur = kMinJerkPeak * std::abs(delta) / omega;
  ph.psi1 = plan_.heading + delta;
  ph.label = label;
  plan_.heading = ph.psi1;
  push(ph);
}

void HumanBehaviour::push_walk(const Vec2& to, double v, const char* label) {
  const double D = (to - plan_.base).norm();
  if (D < 0.01) return;
  Phase ph;
  ph.kind = PhaseKind::kWalk;
  ph.p1 = to;
  ph.speed = v;
  ph.dur = D / v;
  ph.gait_k = gait_gain(geo_, v, max_speed());
  ph.label = label;
  plan_.base = to;
  plan_.gait_phase += 2.0 * kPi * D / kStride;
  plan_.gait_k = 0.0;
  push(ph);
}

void HumanBehaviour::push_step_back(double v) {
  // Standing at a table (body centre closer than kBodyClearance): a step back from it, facing as before, before any
  // turn. Turned to walk along the table's edge at once, the hanging arm (half the shoulder width out to the side)
  // swept through the bench and flung a shell lying there 1.4 m (box_filling.yaml seed 2, leave_zone 0.10 m from it).
  const double here = path_clearance(plan_.base, plan_.base);
  if (!(here < kBodyClearance) || furniture_.empty()) return;
  const double step = kBodyClearance + 0.02 - here;
  Vec2 best = plan_.base;
  double best_c = here;
  for (int k = 0; k < 16; ++k) {
    const Vec2 q = plan_.base + step * Vec2(std::cos(k * kPi / 8), std::sin(k * kPi / 8));
    const double c = path_clearance(q, q);
    if (c > best_c + 1e-6) best = q, best_c = c;
  }
  if (best_c > here + 0.01) {
    push_stow("stowing arms");
    push_walk(best, std::min(v, 0.5), "stepping back");
  }
}

void HumanBehaviour::push_walk_to(const Vec2& to, double v) {
  if ((to - plan_.base).norm() < 0.01) return;
  push_stow("stowing arms");
  push_step_back(v);
  const Vec2 delta = to - plan_.base;
  if (delta.norm() < 0.01) return;
  push_turn(std::atan2(delta.y(), delta.x()), "turning");
  push_walk(to, v, "walking");
}

void HumanBehaviour::push_hand(int arm, const Vec3& target, double min_dur, double hand_speed, int track, PhaseEnd end,
                               int end_object, const char* label, double lean1) {
  Skeleton sk;
  compute_skeleton(plan_, sk);
  const Vec3 delta = target - sk[kHand[arm]];
  const double peak = kMinJerkPeak * delta.norm();
  const double v = speed_of(hand_speed);
  Phase ph;
  ph.kind = PhaseKind::kHand;
  ph.label = label;
  ph.lean1 = lean1;
  ph.end = end;
  ph.end_arm = arm;
  ph.end_object = end_object;
  ArmMove& mv = ph.arm[static_cast<std::size_t>(arm)];
  mv.active = true;
  mv.end_mode = ArmMode::kWorld;
  mv.track_object = track;
  mv.to = target;
  if (track >= 0 && model_ != nullptr) mv.to = target - scratch2_;  // scratch2_: tracked object's position now
  const double lean_time =
      kMinJerkPeak * std::abs(lean1 - plan_.lean) * geo_.shoulder_above_pelvis / (0.9 * max_speed());
  ph.dur = std::max({override_ > 0 ? 0.0 : min_dur, peak / v, lean_time, kMinHandTime});
  plan_.arm[static_cast<std::size_t>(arm)].mode = ArmMode::kWorld;
  plan_.arm[static_cast<std::size_t>(arm)].p = target;
  plan_.lean = lean1;
  push(ph);
}

// Where to stand (and how far to lean) for hand `arm` to reach `target`, then the phases to get there and move
// the hand. The trunk pivots at the pelvis; the shoulder is at (hs sin β, ±w, zp + hs cos β) in the heading
// frame. Stand so that the target is straight ahead of the shoulder, at most kReachFraction of the arm away,
// with the smallest lean that does it; step (walk) only when the current spot cannot. `approach_dir` (a
// horizontal unit vector) forces the stance to face along it (pushing). Returns whether the target had to be
// clamped to the reachable sphere.
bool HumanBehaviour::push_go_hand(int arm, const Vec3& target, double min_dur, double hand_speed, int track,
                                  const Vec3* approach_dir, PhaseEnd end, int end_object) {
  const double ys = kSideSign[arm] * geo_.shoulder_half_width;
  const double hs = geo_.shoulder_above_pelvis, zp = geo_.pelvis_z;
  const double Lr = kReachFraction * geo_.arm_reach();
  auto dz_of = [&](double beta) { return target.z() - zp - hs * std::cos(beta); };
  auto fits = [&](double f, double& beta_out) {
    for (int k = 0; k * kLeanStep <= kMaxLean + 1e-9; ++k) {
      const double beta = k * kLeanStep, dx = f - hs * std::sin(beta), dz = dz_of(beta);
      if (dx * dx + dz * dz <= Lr * Lr) {
        beta_out = beta;
        return true;
      }
    }
    return false;
  };
  const Vec2 b = plan_.base, txy = target.head<2>();
  const Vec2 v = txy - b;
  const double d = v.norm();
  Vec2 stand = b;
  double psi = plan_.heading, beta = 0.0;
  bool ok = false, clamped = false;
  if (approach_dir == nullptr && d > std::abs(ys) + 0.05) {
    const double f = std::sqrt(d * d - ys * ys);
    if (f >= kMinForward && fits(f, beta)) {
      psi = std::atan2(v.y(), v.x()) - std::atan2(ys, f);
      ok = true;
    }
  }
  if (!ok) {
    double fstar = 0.0;
    bool found = false;
    for (int k = 0; k * kLeanStep <= kMaxLean + 1e-9 && !found; ++k) {
      const double be = k * kLeanStep, dz = dz_of(be), w2 = Lr * Lr - dz * dz;
      if (w2 < 0) continue;
      const double w = std::sqrt(w2), fmax = hs * std::sin(be) + w;
      if (fmax < kMinForward) continue;
      fstar = std::clamp(hs * std::sin(be) + 0.6 * w, kMinForward, fmax);
      beta = be;
      found = true;
    }
    if (!found) {  // too high or too low even leaning: stand under/over it and clamp
      clamped = true;
      beta = dz_of(0.0) > 0 ? 0.0 : kMaxLean;
      fstar = std::max(kMinForward, hs * std::sin(beta));
    }
    if (approach_dir != nullptr)
      psi = std::atan2(approach_dir->y(), approach_dir->x());
    else if (d > 1e-3)
      psi = std::atan2(v.y(), v.x());
    const Frame f0(Vec2::Zero(), psi);
    const Vec3 off = f0.dir(fstar, ys, 0);
    stand = txy - off.head<2>();
    if ((stand - b).norm() < 0.03) stand = b;
  }
  // Final shoulder: clamp the hand target onto the reachable sphere if needed.
  BodyState fin = plan_;
  fin.base = stand;
  fin.heading = psi;
  fin.lean = beta;
  const Frame ff(stand, psi);
  const Vec3 sh = ff.point(hs * std::sin(beta), ys, zp + hs * std::cos(beta));
  Vec3 goal = target;
  const double reach = 0.999 * geo_.arm_reach();
  if ((goal - sh).norm() > reach) {
    goal = sh + (goal - sh) * (reach / (goal - sh).norm());
    clamped = true;
  }
  if (clamped) {
    ++clamped_reaches_;
    add_event(t_, "reach clamped: target out of reach in ", labels_[static_cast<std::size_t>(current_)].c_str());
  }
  if (stand != b) push_walk_to(stand, speed_of(kStepSpeed));
  if (std::abs(wrap_angle(psi - plan_.heading)) >= 0.02) {
    push_stow("stowing arms");
    push_turn(psi, "turning to target");
  }
  // Via a point 10 cm above: the hand comes down onto the target (into a box, onto an item) instead of sweeping
  // through walls. (Not a curved path: a vertical bump on the straight path can run it through the shoulder,
  // where the IK's minimum reach makes the hand whip round.)
  const Vec3 above = goal + Vec3(0, 0, kApproachHeight);
  if ((above - sh).norm() <= reach) {
    push_hand(arm, above, min_dur, hand_speed, track, PhaseEnd::kNone, -1, "moving hand", beta);
    push_hand(arm, goal, 0.0, std::min(hand_speed, 0.5), track, end, end_object, "lowering hand", beta);
  } else {
    push_hand(arm, goal, min_dur, hand_speed, track, end, end_object, "moving hand", beta);
  }
  return clamped;
}

void HumanBehaviour::start_action(int i, double t) {
  current_ = i;
  stage_ = 0;
  action_running_ = true;
  rot_round_ = 0;
  actual_start_[static_cast<std::size_t>(i)] = t;
  add_event(t, "started ", labels_[static_cast<std::size_t>(i)].c_str());
}

// Plans the next stage of the current action; false when the action has no more stages.
bool HumanBehaviour::plan_stage() {
  const auto i = static_cast<std::size_t>(current_);
  const io::HumanAction& a = spec_.script[i];
  const TimelineEntry& e = timeline_[i];
  const int arm = a.hand == "left" ? kLeft : kRight;
  const int obj = action_object_[i];
  const mjData* d = data_;
  const int stage = stage_++;
  const double r_hand = geo_.radius[static_cast<std::size_t>(HumanSegment::kHandR)];
  auto hand_now = [&]() {
    Skeleton sk;
    compute_skeleton(plan_, sk);
    return sk[kHand[arm]];
  };
  switch (a.type) {
    case ActionType::kWalkTo:
    case ActionType::kEnterZone: {
      if (stage > 0) return false;
      const Vec2 to = e.target->head<2>();
      double v = speed_of(e.speed);
      const double D = (to - plan_.base).norm();
      if (e.duration_s > 0 && override_ <= 0 && D > 0) v = std::min(kDefaultCap, D / e.duration_s);
      push_walk_to(to, v);
      return true;
    }
    case ActionType::kLeaveZone: {
      if (stage > 0) return false;
      const io::ZoneSpec& z = zones_[static_cast<std::size_t>(action_zone_[i])];
      const Vec2 c = z.center.head<2>(), hsz = 0.5 * z.size.head<2>();
      if (std::abs(plan_.base.x() - c.x()) > hsz.x() || std::abs(plan_.base.y() - c.y()) > hsz.y())
        return true;                      // already outside
      push_step_back(speed_of(e.speed));  // away from the table first; the exits are chosen from there
      const Vec2 p = plan_.base, rel = p - c;
      if (std::abs(rel.x()) > hsz.x() || std::abs(rel.y()) > hsz.y()) return true;  // the step left the zone
      // The nearest side whose straight path keeps the body (kBodyClearance) off the furniture, then 0.3 m beyond
      // it; when every side's path is blocked, the nearest side (as a script that walks through a table gets).
      // A path that starts closer than that (standing at the bench) must not get closer still.
      struct Exit {
        double dist;
        Vec2 to;
      };
      std::array<Exit, 4> exits;
      for (int k = 0; k < 4; ++k) {
        const int axis = k / 2;
        const double sg = (k % 2) ? -1.0 : 1.0;
        Exit& x = exits[std::size_t(k)];
        x.to = p;
        x.to[axis] = c[axis] + sg * (hsz[axis] + 0.3);
        x.dist = hsz[axis] - sg * rel[axis];  // distance to that side
      }
      std::sort(exits.begin(), exits.end(), [](const Exit& a, const Exit& b) { return a.dist < b.dist; });
      const double here = path_clearance(p, p);
      Vec2 to = exits[0].to;
      for (const Exit& x : exits)
        if (path_clearance(p, x.to) >= std::min(kBodyClearance, here - 0.01)) {
          to = x.to;
          break;
        }
      push_walk_to(to, speed_of(e.speed));
      return true;
    }
    case ActionType::kStand:
      if (stage > 0) return false;
      push_hold(e.duration_s, "standing");
      return true;
    case ActionType::kWaitClear: {
      if (stage > 0) return false;
      // Hands at the sides, trunk upright: the co-worker stands back and looks (see poll_wait()).
      push_stow("stowing arms");
      Phase ph;
      ph.kind = PhaseKind::kWaitClear;
      ph.dur = a.timeout_s;  // the longest wait; poll_wait() ends it earlier once the robots are clear
      ph.label = "waiting for the robot to clear";
      push(ph);
      return true;
    }
    case ActionType::kWaitStill: {
      if (stage > 0) return false;
      push_stow("stowing arms");
      Phase ph;
      ph.kind = PhaseKind::kWaitStill;
      ph.dur = a.timeout_s;  // the longest wait; poll_still() ends it earlier once the object is still
      ph.label = "waiting for the object to stop";
      push(ph);
      return true;
    }
    case ActionType::kGuide: {
      if (stage == 0) {  // the hand to G(0), the grasp point with the rig at P
        const Vec3 g0 = rig_W_T_S_ * rig_grip_;
        push_go_hand(arm, g0, 0.0, std::min(e.speed * 4.0, 0.5), -1, nullptr, PhaseEnd::kNone, -1);
        return true;
      }
      if (stage == 1) {  // the sweep: 0 → from, passes × between from and to, → 0, then 0.5 s at P
        guide_legs_ = 0;
        guide_psi_[0] = 0.0, guide_t_[0] = 0.0;
        const double v = std::max(1e-3, e.speed);
        auto leg = [&](double to) {
          const double from = guide_psi_[static_cast<std::size_t>(guide_legs_)];
          guide_psi_[static_cast<std::size_t>(guide_legs_ + 1)] = to;
          guide_t_[static_cast<std::size_t>(guide_legs_ + 1)] =
              guide_t_[static_cast<std::size_t>(guide_legs_)] + std::abs(to - from) * rig_R_ / v;
          ++guide_legs_;
        };
        leg(a.from);
        for (int p = 0; p < a.passes; ++p) leg(p % 2 == 0 ? a.to : a.from);
        leg(0.0);
        guide_phase_ = e.guide_phase;
        Phase ph;
        ph.kind = PhaseKind::kGuide;
        ph.dur = guide_t_[static_cast<std::size_t>(guide_legs_)] + 0.5;
        ph.end_arm = arm;
        ph.label = "guiding the housing";
        push(ph);
        return true;
      }
      if (stage == 2) {  // let go: the hand 0.3 m back towards the body (horizontally)
        Skeleton sk;
        compute_skeleton(plan_, sk);
        Vec3 back = sk[HumanJoint::kPelvis] - sk[kHand[arm]];
        back.z() = 0.0;
        back = back.norm() > 1e-6 ? Vec3(back.normalized()) : Vec3(-1, 0, 0);
        push_hand(arm, sk[kHand[arm]] + 0.3 * back, 0.0, 0.5, -1, PhaseEnd::kNone, -1, "letting go", plan_.lean);
        return true;
      }
      return false;
    }
    case ActionType::kReach:
      if (stage > 0) return false;
      push_go_hand(arm, *e.target, e.duration_s, e.speed, -1, nullptr, PhaseEnd::kNone, -1);
      return true;
    case ActionType::kHandNear: {
      if (stage == 0) {
        const Vec3 o = object_pos(obj, d);
        Skeleton sk;
        compute_skeleton(plan_, sk);
        Vec3 dir = sk[kShoulder[arm]] - o;
        dir = dir.norm() > 1e-6 ? dir.normalized() : Vec3(0, 0, 1);
        push_go_hand(arm, o + a.distance * dir, 0.0, e.speed, -1, nullptr, PhaseEnd::kNone, -1);
        return true;
      }
      if (stage == 1) {
        push_hold(e.duration_s, "holding near object");
        return true;
      }
      return false;
    }
    case ActionType::kPickPlace:
    case ActionType::kRemoveItem:
    case ActionType::kInsertBall: {
      const ObjectRef& o = objects_[static_cast<std::size_t>(obj)];
      const double part = e.duration_s > 0 ? 0.5 * e.duration_s : 0.0;
      const bool free_mode = a.type == ActionType::kPickPlace && a.place == io::PlaceMode::kFreeSpot;
      if (stage == 0 && a.type == ActionType::kPickPlace && e.skipped) {
        add_event(t_, "skipped (randomize): ", labels_[i].c_str());
        return false;
      }
      if (stage == 0 && free_mode &&
          !free_spot(e.target_frame, obj, e.target->head<2>(), e.place_u, e.place_jitter, d).found) {
        char what[96];
        std::snprintf(what, sizeof what, "no free spot in %s for %s: not placed",
                      objects_[static_cast<std::size_t>(e.target_frame)].id.c_str(), o.id.c_str());
        add_event(t_, what, "");
        return false;
      }
      if (stage == 0) {
        // Top grasp: the hand point just above the item's top (5 mm clear of the hand capsule), following the
        // item if it moves (conveyor).
        scratch2_ = object_pos(obj, d);
        pick_origin_ = scratch2_;
        const Vec3 grasp = scratch2_ + Vec3(0, 0, o.half.z() + r_hand + 0.005);
        push_go_hand(arm, grasp, part, e.speed, obj, nullptr, PhaseEnd::kGrasp, obj);
        return true;
      }
      if (stage == 1) {
        // Lift clear of any open box the item is in (bottom above its rim + 3 cm), at least 10 cm.
        const Vec3 ip = object_pos(obj, d);
        double lift = 0.10;
        for (int bx : boxes_) {
          const ObjectRef& box = objects_[static_cast<std::size_t>(bx)];
          if (box.body < 0 || bx == obj) continue;
          const Vec3 c = object_pos(bx, d);
          if (std::abs(ip.x() - c.x()) <= box.half.x() && std::abs(ip.y() - c.y()) <= box.half.y() &&
              ip.z() >= c.z() - box.half.z() - 0.01)
            lift = std::max(lift, c.z() + box.half.z() + 0.03 - (ip.z() - o.half.z()));
        }
        push_hand(arm, hand_now() + Vec3(0, 0, lift), 0.0, e.speed, -1, PhaseEnd::kNone, -1, "lifting", plan_.lean);
        return true;
      }
      if (stage == 2) {
        Vec3 place;
        if (free_mode) {  // a free place of the box now (the robot may have filled some meanwhile)
          const FreeSpot fs = free_spot(e.target_frame, obj, e.target->head<2>(), e.place_u, e.place_jitter, d);
          const ObjectRef& bx = objects_[static_cast<std::size_t>(e.target_frame)];
          char what[112];
          if (fs.found) {
            const Vec3 local(fs.local.x(), fs.local.y(), e.target->z());
            place = object_pos(e.target_frame, d) + object_rot(e.target_frame, d) * local;
            std::snprintf(what, sizeof what, "placing %s at free spot (%d, %d) of %s (%d of %d free)", o.id.c_str(),
                          fs.ix, fs.iy, bx.id.c_str(), fs.free, fs.total);
          } else {
            place = pick_origin_ + Vec3(0, 0, 0.01);
            std::snprintf(what, sizeof what, "no free spot left in %s: %s put back", bx.id.c_str(), o.id.c_str());
          }
          add_event(t_, what, "");
        } else if (e.target && e.target_frame >= 0) {  // in the frame object's current pose (a moved box)
          place = object_pos(e.target_frame, d) + object_rot(e.target_frame, d) * *e.target;
        } else if (e.target) {
          place = *e.target;
        } else {  // beside the avatar on the carrying side, at hip height, from where it drops to the floor
          const Frame f(plan_.base, plan_.heading);
          place = f.point(0.2, kSideSign[arm] * 0.5, geo_.hip_z);
        }
        push_go_hand(arm, place - grasp_offset_, part, e.speed, -1, nullptr, PhaseEnd::kRelease, obj);
        return true;
      }
      if (stage == 3) {
        push_hand(arm, hand_now() + Vec3(0, 0, 0.08), 0.0, std::min(e.speed, 0.5), -1, PhaseEnd::kNone, -1,
                  "retreating", plan_.lean);
        return true;
      }
      return false;
    }
    case ActionType::kPushBox:
    case ActionType::kRotateBox: {
      const ObjectRef& o = objects_[static_cast<std::size_t>(obj)];
      if (stage == 0) {
        const Vec3 c = object_pos(obj, d);
        const Mat3 R = object_rot(obj, d);
        Vec3 dir, contact;
        double depth = 0.0;
        if (a.type == ActionType::kPushBox) {
          dir = Vec3(e.displacement.x(), e.displacement.y(), 0);
          if (dir.norm() < 1e-6) return false;
          depth = dir.norm() + kGap;
          dir.normalize();
          // Support of the box along dir: how far its side is from the centre.
          double ext = 0;
          for (int k = 0; k < 3; ++k) ext += std::abs(dir.dot(R.col(k))) * o.half[k];
          contact = c - dir * (ext + r_hand + kGap);
          // The hand comes down behind the side it pushes: a shell lying there (a spare beside the box) was squeezed
          // between the hand and the bench and shot off at 4.6 m/s (box_filling.yaml seed 1). A person puts the hand
          // beside it: the contact slides along the side (2 cm steps, within 80 % of its half length) to where the
          // hand clears every item by 1 cm.
          const Vec3 t = Vec3::UnitZ().cross(dir).normalized();
          double side = 0;
          for (int k = 0; k < 3; ++k) side += std::abs(t.dot(R.col(k))) * o.half[k];
          const auto clear = [&](const Vec3& q) {
            for (int k : items_) {
              const ObjectRef& it = objects_[static_cast<std::size_t>(k)];
              if (it.body < 0 || (carrying() && carried_id() == it.id)) continue;
              const double ri = std::max(it.half.x(), it.half.y());
              if ((object_pos(k, d) - q).head<2>().norm() < r_hand + ri + 0.01) return false;
            }
            return true;
          };
          double shift = 0;
          bool ok = clear(contact) && clear(contact - 0.06 * dir);
          for (double sft = 0.02; !ok && sft <= 0.8 * side + 1e-9; sft += 0.02)
            for (double sg : {1.0, -1.0})
              if (!ok && clear(contact + sg * sft * t) && clear(contact + sg * sft * t - 0.06 * dir))
                shift = sg * sft, ok = true;
          contact += shift * t;
        } else {
          // Closed loop over up to 4 pushes: each aims at what is still missing of the turn.
          const double yaw = std::atan2(R(1, 0), R(0, 0));
          if (rot_round_ == 0) rot_goal_yaw_ = yaw + e.angle;
          const double remaining = wrap_angle(rot_goal_yaw_ - yaw);
          if (std::abs(e.angle) < 1e-6 || remaining * e.angle <= 0 || std::abs(remaining) < 0.15 * std::abs(e.angle))
            return false;
          // The face towards the human, pushed inwards near one end: torque (n h + σ ℓ t) × (−n) = σ ℓ ẑ with
          // t = ẑ × n, so σ = sign(angle) turns the box the right way. Depth 3 ℓ |missing angle|: the box
          // slides as well as turns.
          const Vec2 to_h = plan_.base - c.head<2>();
          int best = 0;
          double best_dot = -1e9, sign = 1;
          for (int k = 0; k < 2; ++k)
            for (double sg : {1.0, -1.0}) {
              const Vec2 n2 = sg * R.col(k).head<2>();
              const double dt = n2.normalized().dot(to_h);
              if (dt > best_dot) best_dot = dt, best = k, sign = sg;
            }
          const Vec3 n = Vec3(sign * R(0, best), sign * R(1, best), 0).normalized();
          const Vec3 t = Vec3::UnitZ().cross(n);
          const double hn = o.half[best], w = o.half[1 - best], lever = 0.7 * w;
          const double sigma = remaining > 0 ? 1.0 : -1.0;
          contact = c + n * (hn + r_hand + kGap) + t * (sigma * lever);
          dir = -n;
          depth = kGap + 3.0 * lever * std::min(std::abs(remaining), 0.6);
        }
        scratch_ = dir;
        scratch2_ = contact + dir * depth;  // push end point
        push_go_hand(arm, contact - 0.06 * dir, 0.0, e.speed, -1, &dir, PhaseEnd::kNone, -1);
        push_hand(arm, contact, 0.3, std::min(e.speed, 0.5), -1, PhaseEnd::kNone, -1, "touching box", plan_.lean);
        return true;
      }
      if (stage == 1) {
        push_hand(arm, scratch2_, e.duration_s, e.speed, -1, PhaseEnd::kNone, -1, "pushing box", plan_.lean);
        return true;
      }
      if (stage == 2) {
        push_hand(arm, hand_now() - 0.06 * scratch_, 0.0, std::min(e.speed, 0.5), -1, PhaseEnd::kNone, -1, "retreating",
                  plan_.lean);
        return true;
      }
      if (a.type == ActionType::kRotateBox && rot_round_ < 3) {  // measure and push again if short
        ++rot_round_;
        stage_ = 0;
        return plan_stage();
      }
      return false;
    }
  }
  return false;
}

double HumanBehaviour::footprint_distance(const Footprint& f, const Vec2& p) noexcept {
  const double c = std::cos(f.yaw), s = std::sin(f.yaw);
  const Vec2 d = p - f.centre;
  const Vec2 local(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  const Vec2 out = (local.cwiseAbs() - f.half).cwiseMax(0.0);
  return out.norm();
}

double HumanBehaviour::path_clearance(const Vec2& a, const Vec2& b) const noexcept {
  double best = 1e9;
  const int n = 1 + int((b - a).norm() / 0.02);
  for (int i = 0; i <= n; ++i) {
    const Vec2 q = a + (b - a) * (double(i) / n);
    for (const Footprint& f : furniture_) best = std::min(best, footprint_distance(f, q));
  }
  return best;
}

// ---------------------------------------------------------------------------------------------------------------
// Execution

void HumanBehaviour::evaluate(const Phase& ph, double t, const mjData* d, BodyState& s) const {
  s = ph_start_;
  const double tau = ph.dur > 0 ? (t - ph.t0) / ph.dur : 1.0;
  switch (ph.kind) {
    case PhaseKind::kHold:
    case PhaseKind::kWaitClear:
    case PhaseKind::kWaitStill:
      break;
    case PhaseKind::kGuide: {
      ArmState& arm = s.arm[static_cast<std::size_t>(ph.end_arm)];
      arm.mode = ArmMode::kWorld;
      arm.p = guide_point(t);
      break;
    }
    case PhaseKind::kTurn:
      s.heading = ph.psi0 + (ph.psi1 - ph.psi0) * min_jerk(tau);
      break;
    case PhaseKind::kWalk: {
      const double D = (ph.p1 - ph.p0).norm();
      const double walked = std::clamp(ph.speed * (t - ph.t0), 0.0, D);
      s.base = ph.p0 + (ph.p1 - ph.p0) * (walked / D);
      s.gait_phase = ph.phase0 + 2.0 * kPi * walked / kStride;
      s.gait_k = ph.gait_k * smoothstep(std::min({1.0, walked / kGaitRamp, (D - walked) / kGaitRamp}));
      break;
    }
    case PhaseKind::kHand: {
      const double m = min_jerk(tau);
      s.lean = ph.lean0 + (ph.lean1 - ph.lean0) * m;
      for (int k = 0; k < 2; ++k) {
        const ArmMove& mv = ph.arm[static_cast<std::size_t>(k)];
        if (!mv.active) continue;
        Vec3 to = mv.to;
        if (mv.track_object >= 0) to += object_pos(mv.track_object, d);
        s.arm[static_cast<std::size_t>(k)].mode = ArmMode::kWorld;
        s.arm[static_cast<std::size_t>(k)].p = mv.from + (to - mv.from) * m;
      }
      break;
    }
  }
}

void HumanBehaviour::activate(double t0) {
  cur_ = queue_[static_cast<std::size_t>(q_head_)];
  q_head_ = (q_head_ + 1) % kQueue;
  --q_size_;
  cur_.t0 = t0;
  cur_.p0 = st_.base;
  cur_.psi0 = st_.heading;
  cur_.lean0 = st_.lean;
  cur_.phase0 = st_.gait_phase;
  for (int k = 0; k < 2; ++k) {
    ArmMove& mv = cur_.arm[static_cast<std::size_t>(k)];
    if (!mv.active) continue;
    mv.from = skel_[kHand[k]];  // exactly where the hand is: continuous whatever mode it was in
    st_.arm[static_cast<std::size_t>(k)].mode = ArmMode::kWorld;
    st_.arm[static_cast<std::size_t>(k)].p = mv.from;
  }
  ph_start_ = st_;
  phase_active_ = true;
  if (cur_.kind == PhaseKind::kWaitClear) clear_since_ = -1.0, wait_over_ = false;
  if (cur_.kind == PhaseKind::kWaitStill) still_n_ = 0, still_head_ = 0, still_next_t_ = t0, wait_over_ = false;
  set_state_text(cur_.label);
}

void HumanBehaviour::finish_phase(mjData* d) {
  const double te = cur_.t0 + cur_.dur;
  evaluate(cur_, te, d, st_);
  if (cur_.kind == PhaseKind::kWalk) {
    st_.base = cur_.p1;
    st_.gait_k = 0.0;
  }
  for (int k = 0; k < 2; ++k) {
    const ArmMove& mv = cur_.arm[static_cast<std::size_t>(k)];
    if (!mv.active) continue;
    ArmState& a = st_.arm[static_cast<std::size_t>(k)];
    a.mode = mv.end_mode;
    if (mv.end_mode == ArmMode::kBody) a.p = mv.end_local;
  }
  compute_skeleton(st_, skel_);
  phase_active_ = false;
  if (cur_.kind == PhaseKind::kWaitClear) wait_distance_ = kNaN;
  if (cur_.end == PhaseEnd::kGrasp && cur_.end_object >= 0) {
    const ObjectRef& o = objects_[static_cast<std::size_t>(cur_.end_object)];
    carry_object_ = cur_.end_object;
    carry_arm_ = cur_.end_arm;
    grasp_offset_ = object_pos(carry_object_, d) - skel_[kHand[carry_arm_]];
    for (int k = 0; k < 4; ++k) grasp_quat_[static_cast<std::size_t>(k)] = d->qpos[o.qpos + 3 + k];
    add_event(te, "picked ", o.id.c_str());
  } else if (cur_.end == PhaseEnd::kRelease && carry_object_ >= 0) {
    add_event(te, "released ", objects_[static_cast<std::size_t>(carry_object_)].id.c_str());
    carry_object_ = -1;
  }
}

bool HumanBehaviour::next_phase(double t0) {
  for (int guard = 0; q_size_ == 0 && guard < 16; ++guard) {
    plan_ = st_;
    t_ = t0;
    if (!plan_stage()) return false;
  }
  if (q_size_ == 0) return false;
  activate(t0);
  return true;
}

void HumanBehaviour::end_action(double te) {
  const auto i = static_cast<std::size_t>(current_);
  actual_end_[i] = te;
  prev_end_ = te;
  action_running_ = false;
  add_event(te, "finished ", labels_[i].c_str());
  if (current_ + 1 >= static_cast<int>(timeline_.size())) {
    current_ = static_cast<int>(timeline_.size());
    set_state_text("done");
  } else {
    set_state_text("waiting");
  }
}

// wait_clear: looks at the robots at time t (the world's state now) and ends the wait phase once they have kept
// more than `distance` from the region for kWaitClearSettle_s, or at its timeout (the phase's duration).
void HumanBehaviour::poll_wait(double t, const mjData* d) {
  const auto i = static_cast<std::size_t>(current_);
  const io::HumanAction& a = spec_.script[i];
  WatchRegion region;
  if (const int obj = action_object_[i]; obj >= 0) {
    region.center = object_pos(obj, d);
    region.R = object_rot(obj, d);
    region.half = objects_[static_cast<std::size_t>(obj)].half;
  } else {
    region.center = *timeline_[i].target;
  }
  const double dist = clearance_ != nullptr ? clearance_->robot_distance(region) : kInf;
  wait_distance_ = dist;
  const double te = cur_.t0 + cur_.dur;
  char what[96];
  if (dist > a.distance) {
    if (clear_since_ < 0) clear_since_ = t;
    if (t - clear_since_ >= kWaitClearSettle_s && t <= te) {
      cur_.dur = t - cur_.t0;  // the phase ends now
      wait_over_ = true;
      std::snprintf(what, sizeof what, "robot clear after %.1f s: ", cur_.dur);
      add_event(t, what, labels_[i].c_str());
      return;
    }
  } else {
    clear_since_ = -1.0;
  }
  if (t >= te) {
    wait_over_ = true;
    ++wait_timeouts_;
    std::snprintf(what, sizeof what, "wait_clear timed out (robot %.2f m from the region): ", dist);
    add_event(te, what, labels_[i].c_str());
  }
}

// wait_still: samples the object's pose and ends the phase once, over the last `duration` s, no sample's origin lies
// farther than `distance` from the newest and no sample's orientation differs from it by more than `distance` at
// kStillLever_m from the origin (an object turning in place — a cage pivoting about its flange — is not still), the
// wait having lasted that long; or at the timeout.
void HumanBehaviour::poll_still(double t, const mjData* d) {
  constexpr double kStillLever_m = 0.1;  // a hand's width: a turn by angle a moves such a point by a * 0.1 m
  const auto i = static_cast<std::size_t>(current_);
  const io::HumanAction& a = spec_.script[i];
  const double window = timeline_[i].duration_s > 0 ? timeline_[i].duration_s : 1.0;
  const double period = std::max(0.01, window / 200.0);
  const double te = cur_.t0 + cur_.dur;
  char what[96];
  if (t + 1e-12 >= still_next_t_) {
    const Vec3 p = object_pos(action_object_[i], d);
    const Quat q(object_rot(action_object_[i], d));
    still_head_ = (still_head_ + 1) % kStillRing;
    still_ring_[static_cast<std::size_t>(still_head_)] = {t, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()};
    still_n_ = std::min(still_n_ + 1, kStillRing);
    still_next_t_ = t + period;
    if (t - cur_.t0 >= window) {
      double worst = 0.0;
      for (int k = 0; k < still_n_; ++k) {
        const auto& smp = still_ring_[static_cast<std::size_t>((still_head_ - k + kStillRing) % kStillRing)];
        if (smp[0] < t - window - 1e-9) break;
        const double turn = Quat(smp[4], smp[5], smp[6], smp[7]).angularDistance(q);
        worst = std::max({worst, (Vec3(smp[1], smp[2], smp[3]) - p).norm(), turn * kStillLever_m});
      }
      if (worst < a.distance && t <= te) {
        cur_.dur = t - cur_.t0;
        wait_over_ = true;
        std::snprintf(what, sizeof what, "object still after %.1f s: ", cur_.dur);
        add_event(t, what, labels_[i].c_str());
        return;
      }
    }
  }
  if (t >= te) {
    wait_over_ = true;
    ++still_timeouts_;
    add_event(te, "wait_still timed out: ", labels_[i].c_str());
  }
}

double HumanBehaviour::guide_psi(double t) const noexcept {
  const double tau = t - cur_.t0;
  for (int k = 0; k < guide_legs_; ++k) {
    const double t0 = guide_t_[static_cast<std::size_t>(k)], t1 = guide_t_[static_cast<std::size_t>(k + 1)];
    if (tau < t1) {
      const double u = t1 > t0 ? std::clamp((tau - t0) / (t1 - t0), 0.0, 1.0) : 1.0;
      const double p0 = guide_psi_[static_cast<std::size_t>(k)], p1 = guide_psi_[static_cast<std::size_t>(k + 1)];
      return p0 + (p1 - p0) * 0.5 * (1.0 - std::cos(kPi * u));  // raised cosine: slow at the turn-arounds
    }
  }
  return guide_legs_ > 0 ? guide_psi_[static_cast<std::size_t>(guide_legs_)] : 0.0;
}

Vec3 HumanBehaviour::guide_point(double t) const noexcept {
  const double tau = t - cur_.t0;
  const double psi = guide_psi(t);
  const auto& ph = guide_phase_;
  const double beta =
      0.1 * (0.6 * std::sin(2 * kPi * 0.23 * tau + ph[0]) + 0.4 * std::sin(2 * kPi * 0.61 * tau + ph[1]));
  const Mat3 R = rig_W_T_S_.linear() * AngleAxis(psi, Vec3::UnitX()).toRotationMatrix() *
                 AngleAxis(beta, Vec3::UnitY()).toRotationMatrix();
  Vec3 g = rig_W_T_S_.translation() + R * rig_grip_;
  for (int k = 0; k < 3; ++k) g[k] += 0.0005 * std::sin(2 * kPi * 9.0 * tau + ph[std::size_t(2 + k)]);
  return g;
}

bool HumanBehaviour::update(double t, const mjModel* m, mjData* d) {
  if (!bound_ || m != model_ || d == nullptr) return false;
  if (!(t >= t_)) t = t_;  // monotone; also catches NaN
  data_ = d;
  const int n = static_cast<int>(timeline_.size());
  for (int guard = 0; guard < 1024; ++guard) {
    if (phase_active_) {
      if (cur_.kind == PhaseKind::kWaitClear && !wait_over_) poll_wait(t, d);
      if (cur_.kind == PhaseKind::kWaitStill && !wait_over_) poll_still(t, d);
      const double te = cur_.t0 + cur_.dur;
      if (t < te) break;
      finish_phase(d);
      if (!next_phase(te)) end_action(te);
    } else if (!action_running_) {
      const int next = current_ + 1;
      if (current_ >= n || next >= n) break;
      const TimelineEntry& e = timeline_[static_cast<std::size_t>(next)];
      const double start = e.start_s >= 0 ? std::max(e.start_s, prev_end_) : prev_end_ + e.delay_s;
      if (t < start) break;
      start_action(next, start);
      if (!next_phase(start)) end_action(start);
    } else {
      break;
    }
  }
  t_ = t;
  if (phase_active_) {
    evaluate(cur_, t, d, st_);
    compute_skeleton(st_, skel_);
  }

  for (int i = 0; i < kHumanSegmentCount; ++i) {
    const SegmentDef& s = kSegments[static_cast<std::size_t>(i)];
    const Vec3& a = skel_[s.a];
    const Vec3& b = skel_[s.b];
    const Vec3 pos = 0.5 * (a + b);
    Quat q = Quat::Identity();
    if (s.a != s.b)
      q = Quat::FromTwoVectors(Vec3::UnitZ(), b - a);
    else
      q = Quat(Eigen::AngleAxisd(st_.heading, Vec3::UnitZ()));
    const int mid = binding_.mocap[static_cast<std::size_t>(i)];
    for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mid + k] = pos[k];
    d->mocap_quat[4 * mid] = q.w();
    d->mocap_quat[4 * mid + 1] = q.x();
    d->mocap_quat[4 * mid + 2] = q.y();
    d->mocap_quat[4 * mid + 3] = q.z();
  }
  // Kinematic carry: the item rides on the hand with the offset it had at grasp; zeroing qvel keeps the physics
  // step from flinging it (contacts with the hand capsule, gravity) before the next update puts it back.
  if (carry_object_ >= 0) {
    const ObjectRef& o = objects_[static_cast<std::size_t>(carry_object_)];
    const Vec3 p = skel_[kHand[carry_arm_]] + grasp_offset_;
    for (int k = 0; k < 3; ++k) d->qpos[o.qpos + k] = p[k];
    for (int k = 0; k < 4; ++k) d->qpos[o.qpos + 3 + k] = grasp_quat_[static_cast<std::size_t>(k)];
    for (int k = 0; k < 6; ++k) d->qvel[o.dof + k] = 0.0;
  }
  const Vec3& pel = skel_[HumanJoint::kPelvis];
  for (std::size_t z = 0; z < zones_.size(); ++z) {
    const io::ZoneSpec& zs = zones_[z];
    const char inside = std::abs(pel.x() - zs.center.x()) <= 0.5 * zs.size.x() &&
                        std::abs(pel.y() - zs.center.y()) <= 0.5 * zs.size.y();
    if (inside != in_zone_[z]) {
      in_zone_[z] = inside;
      add_event(t, inside ? "entered zone " : "left zone ", zs.id.c_str());
    }
  }
  return true;
}

}  // namespace cellmate::sim
