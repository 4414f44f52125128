// cellmate/sim/pfl_contacts.hpp — power and force limiting (PFL) samples from the simulator's human–robot contacts:
// per check, one contact sample per avatar part that touches a robot (its normal force, body region, transient or
// quasi-static), checked against ISO/TS 15066 Table A.2 (safety::check_contact) and filed in a safety::PflReport over
// the run. A validation output of the runner (ground truth), never a cell input (see app/supervised_cell.hpp).
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid.
//
// Contract
//  - setup() once (allocates); sample(m, d, t) at every human–robot check (the Simulation calls it every 10 physics
//    steps at the end of its separation check, which reads the state, contacts and contact forces of the last
//    mj_step): noexcept, no heap allocation, no I/O, deterministic (fixed
//    iteration order over MuJoCo's arrays, fixed-size buffers). Returns the number of samples of this check (≤ 16).
//  - Force on an avatar part (N, ≥ 0), the sum over its contacts with robot geoms (links, gripper, anything welded
//    to a robot's bodies) of:
//      kMuJoCo       where MuJoCo made a contact (exclude 0, in the constraint solver): the normal component of
//                    mj_contactForce. The avatar is kinematic (mocap, never pushed), so this is the force with which
//                    the robot presses on an immovable body part — MuJoCo's soft contact (the scene's solref/solimp),
//                    not a model of the part's tissue.
//      kSpringModel  where only the capsules interpenetrate (MuJoCo skips contacts between two bodies welded to the
//                    world: a robot's base link and the mocap avatar): F = K_region · δ, δ the capsules' penetration
//                    depth (m) and K_region the body region's effective spring constant (kBodyModel, ISO/TS 15066
//                    Table A.3): the quasi-static force of a body region compressed by δ.
//    A transient sample's force is the larger of that sum and the impact estimate of ISO/TS 15066 Annex A's
//    two-body model, F = v_rel · √(μ K_region), with v_rel the approach speed (below) and μ the reduced mass taken as
//    the body region's effective mass m_H (μ = (1/m_H + 1/m_R)⁻¹ ≤ m_H: an upper bound whatever the robot's
//    effective mass m_R).
//  - Approach speed v_rel (m/s, ≥ 0): of the robot's contact point towards the part along the contact normal, the
//    robot point's velocity from MuJoCo (mj_objectVelocity of its body) minus the avatar point's from the part's
//    pose at the previous check (finite difference over the check period; 0 at the first check).
//  - Body region: safety::region_of(part, along), `along` the position of the part's largest contribution along its
//    capsule (the torso: abdomen below 45 %, chest above).
//  - Transient vs quasi-static (ISO/TS 15066 5.5.5 / Annex A): quasi-static when the part is pinned — at the same
//    check it also touches (within kPinMargin_m) a geom that is neither a robot's nor the avatar's: a table, a
//    fixture, an item, the floor — or when the part's contact has lasted longer than kQuasiStaticAfter_s (0.5 s)
//    without a break between checks; transient otherwise (the part could recoil).
//  - Robot approaching (reported apart, not judged): the robot's contact point moves towards the part along the
//    contact normal faster than kRobotApproach_mps (0.01 m/s). The avatar is kinematic and infinitely strong: a
//    scripted hand driven into a stopped robot pushes the link away while MuJoCo pushes back with whatever the
//    robot's controller and the soft contact give (hundreds of N are possible) — a force that measures the script,
//    not the robot; such samples are not "approaching". Neither is a robot pressing at rest (clamping).
//  - Pressure: not checked (PressureInput::kNone): MuJoCo's point contacts give no contact area, and a Hertz-type area
//    would need tissue and surface moduli this model does not have. The report's pressure columns stay unchecked.
//  - Robot geoms that are not capsules or spheres (gripper boxes) count only through MuJoCo's contacts; pinning is
//    tested against planes, spheres, capsules, ellipsoids, cylinders and boxes (not meshes or height fields).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "cellmate/safety/pfl.hpp"
#include "cellmate/sim/human.hpp"

struct mjModel_;
struct mjData_;

namespace cellmate::sim {

/// ISO/TS 15066:2016 Annex A, Table A.3 body model per body region (safety::BodyRegion order).
struct BodyModelRow {
  double spring_N_per_m;     ///< effective spring constant K, N/m
  double effective_mass_kg;  ///< effective mass m_H, kg
};
/// The values (see pfl_contacts.cpp for their sources and what is UNVERIFIED).
std::span<const BodyModelRow, safety::kBodyRegionCount> body_model_table() noexcept;

inline constexpr double kQuasiStaticAfter_s = 0.5;  ///< a contact longer than this (s) is quasi-static
inline constexpr double kPinMargin_m = 0.002;       ///< a part within 2 mm of a non-robot geom is pinned
/// A robot contact point moving towards the part faster than this (m/s, along the contact normal) approaches it;
/// otherwise the contact is the avatar's doing (a scripted, kinematic hand pushing a robot away) or a press at rest.
inline constexpr double kRobotApproach_mps = 0.01;

enum class PflForceSource : std::uint8_t {
  kMuJoCo,       ///< mj_contactForce's normal force
  kSpringModel,  ///< K_region · penetration depth
  kImpactModel,  ///< transient: v_rel · √(m_H K_region) was the larger
};
const char* to_string(PflForceSource s) noexcept;

/// One avatar part's contact at one check.
struct PflSample {
  safety::AvatarPart part = safety::AvatarPart::kTorso;
  int robot = -1;                                   ///< index of the robot of the largest contribution
  PflForceSource source = PflForceSource::kMuJoCo;  ///< what gave `contact.force_N`
  double mujoco_force_N = 0.0;                      ///< sum of MuJoCo's normal forces on the part from robot geoms, N
  double spring_force_N = 0.0;      ///< sum of K · δ over the capsule pairs MuJoCo has no contact for, N
  double impact_force_N = 0.0;      ///< v_rel · √(m_H K), N (used only for a transient sample)
  double penetration_m = 0.0;       ///< deepest penetration among the part's robot contacts, m
  double approach_speed_mps = 0.0;  ///< v_rel, m/s
  double robot_speed_mps = 0.0;     ///< the robot contact point's speed towards the part (normal component), m/s
  bool robot_approaching = false;   ///< robot_speed_mps > kRobotApproach_mps
  double duration_s = 0.0;          ///< since the part's contact began (0 at its first check), s
  bool pinned = false;              ///< the part touches a non-robot geom too
  safety::PflContact contact;       ///< what was checked (region, kind, force, no pressure)
  safety::PflCheck check;           ///< the result
};

/// Counts over the run (the samples by force source and by kind).
struct PflSampleCounts {
  long samples = 0, mujoco = 0, spring = 0, impact = 0, transient = 0, quasi_static = 0, pinned = 0;
  long robot_approaching = 0, violations_robot_approaching = 0;  ///< samples (violations) with the robot approaching
  double max_force_N = 0.0;
};

class PflContactSampler {
 public:
  /// Binds the avatar's geoms and the robots' bodies (robot_of_body[b]: robot index or −1) of model `m`.
  void setup(const mjModel_* m, const HumanBinding& human, const std::vector<int>& robot_of_body);
  /// One check at simulated time t_s (MuJoCo's contacts and forces of the last mj_step). noexcept,
  /// allocation-free. Returns the number of samples (avatar parts in contact with a robot).
  int sample(const mjModel_* m, const mjData_* d, double t_s) noexcept;

  /// The samples of the last check.
  std::span<const PflSample> last() const noexcept { return {samples_.data(), std::size_t(n_samples_)}; }
  const safety::PflReport& report() const noexcept { return report_; }
  const PflSampleCounts& counts() const noexcept { return counts_; }
  /// The sample of the run with the largest check ratio (a not-permissible one counts as +inf; the first of equals)
  /// and its time (s); NaN time: no sample yet.
  const PflSample& worst() const noexcept { return worst_; }
  double worst_time_s() const noexcept { return worst_t_; }
  bool bound() const noexcept { return bound_; }

 private:
  bool bound_ = false;
  std::array<int, kHumanSegmentCount> part_geom_{};
  std::vector<std::int8_t> part_of_geom_;  // per geom: avatar part index or −1
  std::vector<int> robot_of_geom_;         // per geom: robot index or −1
  std::vector<int> robot_capsules_;        // robot geoms that are capsules or spheres
  std::vector<int> env_geoms_;             // collidable geoms of neither a robot nor the avatar (pinning)
  std::vector<std::uint16_t> seen_;        // per geom: bit p set when MuJoCo has a contact of part p with it
  std::array<double, kHumanSegmentCount> contact_since_{};  // s, NaN: no contact at the last check
  std::array<Vec3, kHumanSegmentCount> prev_pos_{};
  std::array<Mat3, kHumanSegmentCount> prev_rot_{};
  double prev_t_ = -1.0;
  std::array<PflSample, kHumanSegmentCount> samples_{};
  int n_samples_ = 0;
  safety::PflReport report_;
  PflSampleCounts counts_;
  PflSample worst_;
  double worst_t_ = std::numeric_limits<double>::quiet_NaN();
};

/// The run summary's `pfl` block (cellmate run's summary.json): checks, violations, samples by force source and kind,
/// samples and violations with the robot approaching (kRobotApproach_mps), per body region with checks: checks,
/// violations, max force, max ratio ("inf" for a transient contact where none is permissible), the worst reason,
/// first/last violation time; the worst region; the model in one line.
nlohmann::json pfl_summary_json(const PflContactSampler& sampler);

}  // namespace cellmate::sim
