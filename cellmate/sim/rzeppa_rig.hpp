// cellmate/sim/rzeppa_rig.hpp — the simulated Rzeppa joint assembly rig of seed 004 (§3, §5, §7, §8): the
// contact the robot meets when it articulates the housing about the insertion tool, as a spring model applied to
// the robot's last link each physics step, plus the cage's end stops, the operator's ball insertions, the jam and
// its unblocking, and the operator's hand-guiding spring for the teaching. docs/rzeppa_rig.md has the model, the
// figures measured with it and why each stiffness is what it is.
//
// Contract:
//  - Frames: world W; the rig (support) frame F_S = the object's pose (W_T_S): origin S the joint centre, x the
//    cage's inclination axis (the arc plane's normal), z the tool axis from the robot's side into the joint, y =
//    z × x. The flange frame F (the robot's tool site, i.e. last link · tool()) is read from mjData every step,
//    never from a cell. The housing centre H = W_T_F · (0, 0, R), R = RzeppaSpec::radius. On the true arc the
//    flange origin is E(ψ) = S − R cos ψ z + R sin ψ y with its z axis through S.
//  - ψ = atan2((E − S)·y, −(E − S)·z) (0 at P), β = asin((E − S)·x / R) (off-plane tilt, free: the CV joint).
//  - States: kFree while s = (H − S)·z < −insert_depth and not latched (no force); kInserting once s ≥
//    −insert_depth: the part of d = H − S across z is sprung, the axial part only when s > 0 (the tool bottoms);
//    kLatched once s ≥ 0 was reached: the full 3-D d is sprung; back to kInserting only when |ψ| < 0.05 and |β| <
//    0.05 rad and s < −2·clearance (pulled straight out). Spring: F = −k (|v| − c) v/|v| for |v| > c (v the sprung
//    part of d, c the clearance), plus −b v̇_H on the same components, only while |v| > c (no damping in the
//    backlash). Latched: beyond a stop a moment −k_s (ψ − stop) x; jammed: −k_j (ψ − ψ_lock) x both ways.
//  - Guide (RigHands::guiding): F = k_h (hand − G) + b_h (v_hand − v_G), clamped to hand_force_limit, at the grasp
//    point G = W_T_F · (grip + (0, 0, R)) — i.e. H + W_R_F·grip — on the housing; v_hand by finite difference of
//    the hand points between pre_step() calls.
//  - Every force acts on the robot's last link through xfrc_applied (force at its COM plus the moment of each
//    force about the COM), overwritten each step: the robot's joints feel it (qfrc_actuator of a position servo).
//  - Balls: a ball (free sphere item of RzeppaSpec::balls) not in a hand whose centre is within capture_distance of
//    the opening W_T_S · opening while |ψ − open_stop| < 0.1 and latched is captured: from then on its qpos is its
//    pose in the flange frame at capture, qvel 0, its geom's contype/conaffinity 0. A ball once carried, now free,
//    not captured and 0.2 m below S is dropped (once). The jam_ball-th capture locks the cage from the next step
//    at that step's ψ; it is freed once a hand point has been within unblock_distance of S for unblock_time s in
//    total (from that capture on).
//  - pre_step() allocates nothing, throws nothing, does no I/O (tested): events are fixed-size text in a
//    fixed-capacity buffer the Simulation drains.
// Choices left open here: the housing's moments about its own axis (β, the turn about z) are free; the rig
// models no contact geometry (see docs/rzeppa_rig.md for what that leaves out). Not a certified safety function
// (ISO 13849): this is a simulator.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/io/scenario.hpp"

struct mjModel_;
struct mjData_;

namespace cellmate::sim {

class CellWorld;

enum class RigState : std::uint8_t { kFree, kInserting, kLatched };
const char* to_string(RigState s) noexcept;

/// What the rig needs to know of the operator each step (the Simulation fills it from HumanBehaviour).
struct RigHands {
  bool valid = false;                                    ///< a co-worker exists
  std::array<Vec3, 2> hand{Vec3::Zero(), Vec3::Zero()};  ///< hand points (left, right), world, m
  int carried_ball = -1;  ///< index into RzeppaSpec::balls of the ball in a hand, −1 for none
  bool guiding = false;   ///< a guide action holds the housing (the hand spring acts)
  int guide_hand = 1;     ///< 0 left, 1 right
};

/// A ball's capture, in order.
struct RigCapture {
  int ball = -1;     ///< index into RzeppaSpec::balls
  double t_s = 0.0;  ///< s, simulated time
};

/// Ground truth of the rig, for the evaluation only (a cell never reads it for control).
struct RzeppaRigTruth {
  Iso3 W_T_S = Iso3::Identity();  ///< the support frame in the world
  double radius_m = 0.0;          ///< R
  RigState state = RigState::kFree;
  double psi_rad = 0.0, beta_rad = 0.0;    ///< cage inclination and off-plane tilt
  Vec3 W_d = Vec3::Zero();                 ///< m, H − S, world
  Vec3 W_f_H = Vec3::Zero();               ///< N, total force the rig applies on the housing, world
  Vec3 W_m_H = Vec3::Zero();               ///< N·m, its moment about H, world
  Vec3 S_f_H = Vec3::Zero();               ///< N, the same force in F_S axes
  Vec3 S_m_H = Vec3::Zero();               ///< N·m, the moment about H in F_S axes
  double peak_force_N = 0.0;               ///< max |W_f_H| so far
  double peak_moment_Nm = 0.0;             ///< max |W_m_H| so far
  double engaged_s = -1.0;                 ///< s, first free → inserting; −1 never
  double latched_s = -1.0;                 ///< s, first latch; −1 never
  std::vector<RigCapture> captured;        ///< in order of capture
  std::vector<int> dropped;                ///< ball indices dropped
  double jammed_s = -1.0, freed_s = -1.0;  ///< s, −1 never
  bool jammed = false;                     ///< locked now
  double jam_psi_rad = 0.0;                ///< ψ_lock
  double unblock_accum_s = 0.0;            ///< s, a hand near S since the jam
  Vec3 W_f_hand = Vec3::Zero();            ///< N, the guiding hand's force on G now
  double guide_work_J = 0.0;               ///< ∫|F · v_hand| dt over guide actions
  double guide_force_distance_J = 0.0;     ///< ∫|F| |dx_hand| over guide actions
  double guide_time_s = 0.0;               ///< s spent guiding
  double ball_lift_work_J = 0.0;           ///< Σ m g Δz⁺ of carried balls (the operator lifting them)
  double rig_work_J = 0.0;   ///< ∫(|F·v_H| + |M·ω|) dt: the arm's work against the engagement, stops and jam
  double lift_work_J = 0.0;  ///< Σ mass · g · Δz⁺ of the housing centre: the arm lifting the joint
};

/// One event, fixed-size text ("rig: latched").
struct RigEvent {
  double t_s = 0.0;
  std::array<char, 96> text{};
};

class RzeppaRig {
 public:
  /// Binds the rig object `spec` (kind rzeppa_rig) of a built world: its holding robot, the robot's last link and
  /// tool site, the balls' bodies. Errors: not a rig, no such robot, a ball that is not a free sphere body.
  static Result<RzeppaRig> create(const CellWorld& world, const io::ObjectSpec& spec);

  /// Computes and applies the rig's wrench for the step about to run at simulated time t (s): call after the
  /// state's kinematics and velocities are current (mj_step1, or mj_forward) and before the integration (mj_step2).
  /// Allocation-free.
  void pre_step(mjModel_* m, mjData_* d, double t, const RigHands& hands) noexcept;

  const RzeppaRigTruth& truth() const noexcept { return truth_; }
  /// Moves the true support frame W_T_S (tests: the lock and the stops are measured against it from the next
  /// pre_step; the visual support body stays where it was built).
  void set_frame(const Iso3& W_T_S) noexcept { truth_.W_T_S = W_T_S; }
  const io::RzeppaSpec& spec() const noexcept { return spec_; }
  const std::string& id() const noexcept { return id_; }
  int robot() const noexcept { return robot_; }  ///< index into CellWorld::robots()
  double mass_kg() const noexcept { return mass_; }
  /// What the robot carries below its flange (the object's mass on the housing cylinder's centre, flange frame):
  /// what a cell must add to its dynamics model (docs/rzeppa_rig.md).
  Vec3 flange_com() const noexcept;
  /// Ball index for an item id, −1 if not a ball of this rig.
  int ball_index(std::string_view item_id) const noexcept;
  const std::string& ball_id(int i) const noexcept { return balls_[std::size_t(i)].id; }

  /// Events since the last clear_events() (up to kMaxEvents; later ones are counted in events_dropped()).
  static constexpr int kMaxEvents = 64;
  int event_count() const noexcept { return n_events_; }
  const RigEvent& event(int i) const noexcept { return events_[std::size_t(i)]; }
  void clear_events() noexcept { n_events_ = 0; }
  int events_dropped() const noexcept { return events_dropped_; }

 private:
  RzeppaRig() = default;
  void add_event(double t, const char* text) noexcept;

  struct Ball {
    std::string id;
    int body = -1, qpos = -1, dof = -1, geom = -1;
    double mass = 0.0;
    bool captured = false, dropped = false, ever_carried = false;
    Vec3 F_p = Vec3::Zero();                ///< position in the flange frame at capture
    std::array<double, 4> F_q{1, 0, 0, 0};  ///< orientation (w x y z) relative to the flange at capture
    double last_z = 0.0;
  };

  io::RzeppaSpec spec_;
  std::string id_;
  double mass_ = 0.0;
  double last_H_z_ = 0.0;
  bool have_last_H_ = false;
  int robot_ = -1, link_body_ = -1, tool_site_ = -1;
  std::vector<Ball> balls_;
  RzeppaRigTruth truth_;
  bool jam_pending_ = false;
  int captures_ = 0;
  double last_t_ = -1.0;
  Vec3 last_hand_[2] = {Vec3::Zero(), Vec3::Zero()};
  bool have_last_hand_ = false;
  std::array<RigEvent, kMaxEvents> events_{};
  int n_events_ = 0, events_dropped_ = 0;
};

}  // namespace cellmate::sim
