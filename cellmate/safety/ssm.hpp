// cellmate/safety/ssm.hpp — speed and separation monitoring (SSM) of seed 001 (P03, P05, P08): the protective
// distance S (constant, ISO/TS 15066; adaptive with the fuzzy α), the speed factor k(d), the closest pair between a
// human point cloud and the robot as spheres, the directed speeds, and the path-preserving time scaling.
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid that runs beside —
// never instead of — a certified safety controller.
//
// ---- Contract ---------------------------------------------------------------------------------------------------
// Everything here is in the world frame, SI units (m, s, m/s; temperatures °C). Construction (create(), build_*)
// validates and may allocate; every per-cycle function (marked "per cycle") is noexcept, allocates nothing, locks
// nothing and has a bounded cost. Non-finite input yields the safe answer — k = 0 — and a reason, never a NaN.
//
// The formulas (seed 001 line numbers; P08's equation numbers unless said otherwise):
//   eq. (1)  S     = v_H T_R + v_H T_S + v_R T_R + B + C + Z_S + Z_R          (L2038; = P03 eq. (3), L765)
//            the ISO/TS 15066 §5.5.4 protective separation distance S_p = S_h + S_r + S_s + C + Z_d + Z_r with
//            S_h = v_H (T_R + T_S), S_r = v_R T_R, S_s = B, Z_d = Z_S. v_H by ISO 13855:2010 §6.2: 2.0 m/s; where
//            that S exceeds 0.5 m, S is recomputed with 1.6 m/s but not below 0.5 m (P08 L2042: "2000 mm/s with the
//            option to use 1600 mm/s when S > 500 mm"; P03 L756 words the condition on d, ISO and P08 on S).
//   eq. (2)  S(t)  = α(t) [v_H(t) T_R + v_H(t) T_S + v_R(t) T_R] + B + C + Z_S + Z_R   (L2055; = P07 eq. (1) L1869,
//            P03 eq. (11) L890), α ∈ [0, 1] from fuzzy_risk.hpp, v_H(t), v_R(t) the directed speeds below.
//   eq. (8)  (P_H, P_R) = argmin over human points × robot spheres of ‖P_H − c_j‖ − r_j   (L2168, L2178; P03
//            eq. (4) L816, L830): P_R on sphere j's surface on the line from its centre c_j to P_H; d = that minimum.
//   eq. (12) ṗ_R = J_p(q) q̇, J_p the positional Jacobian of the point P_R fixed on sphere j's link (L2200).
//   eq. (13) v_H = |ṗ̂_Hᵀ (p_R − p̂_H)/‖p_R − p̂_H‖|,  eq. (14) v_R = |ṗ_Rᵀ (p̂_H − p_R)/‖p̂_H − p_R‖|  (L2206–2209),
//            p̂_H, ṗ̂_H the human tracker's estimate of P_H (an LKF in P08; not part of this module: an input).
//   fuzzy inputs (L2233–2235): ḋ = d‖p̂_H − p_R‖/dt = uᵀ(ṗ̂_H − ṗ_R), u = (p̂_H − p_R)/‖p̂_H − p_R‖ (analytic: the
//            rate of the distance between the two points as they move; the papers do not say how they differentiate;
//            finite differences of d would jump whenever P_H moves across the body), and ṗ_R · ṗ̂_H.
//   k(d)     0 for d ≤ S (L2051: "equal to or less than S, the robot system stops"), 1 for d ≥ νS (ν = 2, L2351),
//            between them a polynomial blend of x = (d − S)/((ν − 1) S) — "of order at least 3" (L2274): the cubic
//            3x² − 2x³ by default (k and dk/dd continuous at both ends: C¹, slope 0 at S and at νS), or the quintic
//            10x³ − 15x⁴ + 6x⁵ (C²). P05's d_d, d_w (L1260) are S and an explicit warning distance.
//   time scaling, eqs. (15)–(20) (L2261–2288; P03 eqs. (12)–(17)): q_h = p5(τ_h), τ_{h+1} = τ_h + k_h T_c,
//            q̇_h = p4(τ_h) k_h. The geometric path is that of p5 whatever k does; k = 0 holds q_h.
//   several robots (P05 L1284–1288): one k per robot (independent tasks), or one shared k for all (cooperating
//            robots) — the "most dangerous" robot's: the smallest k (default of the shared policy; with the same k(d)
//            curve for all it is the most dangerous by construction) or the k of the robot closest to the human
//            (P05's example metric).
//
// ---- Choices the seed leaves open (each stated where it is made; docs/safety_ssm.md collects them) ------------------
//  - Parameter defaults: T_R, T_S, B, C, Z_S, Z_R from P03 Table 3 (L1007–1012), the only values in the seed.
//    B is printed "0.563 mm" (L1009) and is used as printed; it may be a misprint of 0.563 m.
//  - Robot spheres (build_robot_spheres): a sphere of 0.05 m radius (P03 L822: "a 0.10 m diameter security sphere
//    around each frame") on every link frame 1 … n and on the tool frame, plus dummy frames every ≤ 0.10 m along each
//    link: along the model's collision capsules (default; radius √(r² + (h/2)²) for spacing h, so that the spheres
//    cover the capsule, not just touch it) or along the straight segment between consecutive frame origins (the
//    seed's literal chain, radius 0.05 m). The base (link 0) carries none: it does not move towards anybody.
//  - Closest pair: brute force over all points × spheres, vectorised over the spheres, with one finiteness check per
//    point: 0.28 ms for 20 000 points × 30 spheres (bench_safety, this 2-core machine under load; target 2 ms). Not a
//    k-d tree: the cloud changes every frame, so the tree is built every frame — nanoflann's build plus 30 queries
//    measured 1.9 ms in the same run. No early-out (bounding boxes of point blocks could skip blocks of a cloud in
//    image order): not tried, the plain loop meets the target 7 times over.
//  - No tracker estimate (HumanEstimate::valid false): v_H = the ISO constant (eq. (1)'s 2.0 m/s) and α = 1 — the
//    standard's distance — with p̂_H = P_H.
//  - Time scaling: k_h is rate-limited (rises ≤ 2 /s, falls ≤ 1/T_S = 12.5 /s, so that 1 → 0 takes at most the T_S
//    the protective distance budgets for the stop); then per joint |q̇_{h+1} − q̇_h| ≤ T_c (max|p4| r + max|p5''|),
//    r the larger rate: continuous velocity. Rate limits of +inf give the seed's literal eq. (18).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"
#include "cellmate/safety/fuzzy_risk.hpp"

namespace cellmate::safety {

inline constexpr int kSsmMaxRobots = 4;
/// Spheres per robot (fixed so that the closest-pair kernel keeps its per-sphere minima on the stack).
inline constexpr int kMaxRobotSpheres = 256;

// =====================================================================================================================
// Protective distance, eqs. (1) and (2)
// =====================================================================================================================

enum class HumanSpeedRule : std::uint8_t {
  kIso13855,  ///< 2.0 m/s; 1.6 m/s (S ≥ 0.5 m) where S at 2.0 m/s exceeds 0.5 m — ISO 13855:2010 §6.2
  kConstant,  ///< always human_speed_m_per_s
};
enum class SpeedBlend : std::uint8_t {
  kCubic,    ///< 3x² − 2x³: C¹ (the lowest order L2274 allows)
  kQuintic,  ///< 10x³ − 15x⁴ + 6x⁵: C²
};

struct SsmParams {
  double reaction_time_s = 0.10;         ///< T_R — seed 001 L1007 (P03 Table 3)
  double stopping_time_s = 0.08;         ///< T_S — seed 001 L1008
  double braking_distance_m = 0.563e-3;  ///< B — seed 001 L1009, "0.563 mm" as printed
  double intrusion_distance_m = 0.20;    ///< C — seed 001 L1012 (P03's choice, L1003)
  double sensor_uncertainty_m = 0.1067;  ///< Z_S (ISO/TS 15066's Z_d) — seed 001 L1011
  double robot_uncertainty_m = 0.001;    ///< Z_R — seed 001 L1010
  double human_speed_m_per_s = 2.0;      ///< v_H of eq. (1): ISO 13855:2010 §6.2 (K = 2000 mm/s); seed 001 L2042
  double human_speed_far_m_per_s = 1.6;  ///< K = 1600 mm/s where S > 500 mm: ISO 13855:2010 §6.2; L2042
  double far_distance_m = 0.5;           ///< the 500 mm of that rule (S is then not below it)
  HumanSpeedRule human_speed_rule = HumanSpeedRule::kIso13855;  ///< a choice: P08 L2042 calls it an option
  double nu = 2.0;                                              ///< ν: warning distance νS — seed 001 L2351
  SpeedBlend blend = SpeedBlend::kCubic;                        ///< a choice (L2274: order ≥ 3)
  /// A k(d) below this is 0: no creeping at a few per cent of the speed (a choice, not in the seed; 0: off). The
  /// adaptive S(t)'s violations of the 50-seed campaign were the robot creeping at k ≈ 0.05–0.23 beside a co-worker
  /// standing still whom the pipeline saw 0.1–0.4 m too far (docs/safety_ssm.md).
  double min_speed_factor = 0.0;
};
Status validate(const SsmParams& p);

/// The terms of S (ISO/TS 15066 §5.5.4 names), m.
struct ProtectiveDistance {
  double human_m = 0.0;              ///< S_h = α v_H (T_R + T_S)
  double reaction_m = 0.0;           ///< S_r = α v_R T_R
  double braking_m = 0.0;            ///< S_s = B
  double margins_m = 0.0;            ///< C + Z_S + Z_R
  double total_m = 0.0;              ///< S
  double human_speed_m_per_s = 0.0;  ///< the v_H used
};

/// Eq. (1): the constant protective distance (α = 1) for the robot speed v_R (its maximum, L2043), v_H by the rule.
ProtectiveDistance protective_distance_iso(const SsmParams& p, double robot_speed_m_per_s) noexcept;
/// Eq. (2): the adaptive protective distance for α and the directed speeds v_H(t), v_R(t). Per cycle.
ProtectiveDistance protective_distance_adaptive(const SsmParams& p, double alpha, double human_speed_m_per_s,
                                                double robot_speed_m_per_s) noexcept;

// =====================================================================================================================
// Speed factor k(d)
// =====================================================================================================================

/// k for the distance d, protective distance S and warning distance S_w (> S; νS in P03/P08, d_w in P05). Per cycle.
/// 0 for d ≤ S, 1 for d ≥ S_w, the blend between; S_w ≤ S gives the step (d > S). NaN/Inf d or S: 0.
double speed_factor(double d, double S, double S_warn, SpeedBlend blend = SpeedBlend::kCubic) noexcept;
/// dk/dd, 1/m (0 outside (S, S_w)); the blend's slope, for tests and plots.
double speed_factor_slope(double d, double S, double S_warn, SpeedBlend blend = SpeedBlend::kCubic) noexcept;

enum class MultiRobotPolicy : std::uint8_t {
  kPerRobot,       ///< independent tasks: each robot its own k (P05 L1286)
  kSharedMinimum,  ///< cooperating robots: every robot the smallest k (the most dangerous, P05 L1288)
  kSharedClosest,  ///< cooperating robots: every robot the k of the robot closest to the human (P05 L1288's example)
};
const char* to_string(MultiRobotPolicy p) noexcept;
/// Applies the policy: k_out[r] from k_in[r] and the distances d[r] (NaN: robot r's input was bad; its k_in is 0).
/// Returns the index of the robot whose k is shared (−1 for kPerRobot). Per cycle.
int apply_policy(MultiRobotPolicy policy, std::span<const double> k_in, std::span<const double> distance_m,
                 std::span<double> k_out) noexcept;

// =====================================================================================================================
// The robot as spheres, and the closest pair of eq. (8)
// =====================================================================================================================

/// One sphere fixed on a link: the frame spheres and the dummy frames of P03 L822.
struct RobotSphere {
  int link = 1;                ///< 1 … dof (moved by joints 0 … link − 1)
  Vec3 centre = Vec3::Zero();  ///< in the link's frame, m
  double radius_m = 0.05;
};

enum class DummyFrames : std::uint8_t {
  kCapsules,  ///< along each collision capsule of the model, radius covering the capsule
  kChain,     ///< along the straight segment between consecutive frame origins, radius frame_radius_m
  kNone,      ///< frames only
};
struct SphereModelParams {
  double spacing_m = 0.10;       ///< dummy frames at most this far apart along a link — the brief's 0.10 m (a choice)
  double frame_radius_m = 0.05;  ///< the 0.10 m diameter security sphere around each frame — seed 001 L822
  DummyFrames dummies = DummyFrames::kCapsules;
  bool tool_frame = true;  ///< a sphere on the tool frame too ("the last frame … an end-effector tool", L822)
};

/// The spheres of a robot model (see the header comment). Spheres with the same centre (frames on one axis, e.g.
/// the SIA5F's S and L) are merged into the larger one. Not real-time.
Result<std::vector<RobotSphere>> build_robot_spheres(const robot::RobotModel& model, const SphereModelParams& p = {});

/// The spheres of one robot in the world at one q: structure of arrays, padded to a multiple of 4 with spheres that
/// are never closest. Sizes fixed at construction.
class WorldSpheres {
 public:
  WorldSpheres() = default;
  explicit WorldSpheres(std::vector<RobotSphere> spheres);
  /// Places every sphere from the frames of `kd` (forward_kinematics of the same model). Per cycle.
  void update(const robot::KinematicsData& kd) noexcept;
  /// Places them from world centres given directly (tests, benchmarks, other models). Per cycle; count = size().
  void set_world(std::span<const Vec3> centres) noexcept;
  int size() const noexcept { return n_; }
  int padded_size() const noexcept { return int(x_.size()); }
  const RobotSphere& sphere(int j) const noexcept { return spheres_[std::size_t(j)]; }
  Vec3 centre(int j) const noexcept { return {x_[std::size_t(j)], y_[std::size_t(j)], z_[std::size_t(j)]}; }
  const double* x() const noexcept { return x_.data(); }
  const double* y() const noexcept { return y_.data(); }
  const double* z() const noexcept { return z_.data(); }
  const double* r() const noexcept { return r_.data(); }

 private:
  std::vector<RobotSphere> spheres_;
  std::vector<double> x_, y_, z_, r_;
  int n_ = 0;
};

struct ClosestPair {
  bool found = false;      ///< some human point (false: the cloud is empty)
  bool all_finite = true;  ///< every human point finite (false: the answer is not to be used)
  double distance_m = std::numeric_limits<double>::infinity();  ///< d of eq. (8) (< 0: P_H inside a sphere)
  int point = -1;                                               ///< index of P_H in the cloud
  int sphere = -1;                                              ///< index of the closest sphere
  Vec3 human_point = Vec3::Zero();                              ///< P_H, world, m
  Vec3 robot_point = Vec3::Zero();                              ///< P_R, world, m (on the sphere's surface)
  Vec3 sphere_centre = Vec3::Zero();                            ///< c_j, world, m
};

/// Eq. (8) by brute force: the closest human point to every sphere (squared distances, vectorised over the spheres),
/// then the sphere with the smallest ‖P_H − c_j‖ − r_j and its point. Ties: the lowest sphere, then point index.
/// Per cycle (O(points × spheres)).
void closest_pair(std::span<const Vec3> points, const WorldSpheres& spheres, ClosestPair& out) noexcept;
/// The same by the definition (a double loop over ‖P_H − c_j‖ − r_j): the test reference.
void closest_pair_reference(std::span<const Vec3> points, const WorldSpheres& spheres, ClosestPair& out) noexcept;

/// Eq. (12): ṗ_R = J_p(q) q̇ of the world point p fixed on `link`. Per cycle.
Vec3 robot_point_velocity(const robot::RobotModel& model, const robot::KinematicsData& kd, int link,
                          const Vec3& point_world, const JointVector& dq) noexcept;

/// Eqs. (13), (14) and the fuzzy inputs for one pair.
struct PairSpeeds {
  Vec3 direction = Vec3::Zero();  ///< u = (p̂_H − p_R)/‖p̂_H − p_R‖ (0 when the two coincide)
  double human_m_per_s = 0.0;     ///< v_H of eq. (13), ≥ 0
  double robot_m_per_s = 0.0;     ///< v_R of eq. (14), ≥ 0
  double ddot_m_per_s = 0.0;      ///< ḋ = uᵀ(ṗ̂_H − ṗ_R) (< 0: approaching)
  double dot_m2_per_s2 = 0.0;     ///< ṗ_R · ṗ̂_H
};
/// Per cycle. When p̂_H = p_R (within 1e-9 m) the direction is undefined: u = 0, v_H = ‖ṗ̂_H‖, v_R = ‖ṗ_R‖ and
/// ḋ = −(v_H + v_R) (the worst case).
PairSpeeds pair_speeds(const Vec3& human_position, const Vec3& human_velocity, const Vec3& robot_point,
                       const Vec3& robot_velocity) noexcept;

// =====================================================================================================================
// The monitor: one step per control (or perception) cycle for up to kSsmMaxRobots robots and one human cloud
// =====================================================================================================================

enum class SsmStatus : std::uint8_t {
  kClear,    ///< every k is 1
  kSlowed,   ///< some k in (0, 1)
  kStopped,  ///< some k is 0
};
enum class SsmReason : std::uint8_t {
  kNone,
  kNoHuman,               ///< the cloud is empty: nothing to keep a distance from (k = 1)
  kProtectiveDistance,    ///< d < νS: slowed, or stopped for d ≤ S
  kSharedFactor,          ///< this robot runs at another robot's k (shared policy)
  kNonFinitePoints,       ///< a NaN/Inf human point: every robot k = 0
  kNonFiniteTemperature,  ///< the temperature of P_H is NaN/Inf (P08 rules): k = 0
  kStalePoints,           ///< the cloud is older than max_points_age_s: every robot k = 0
  kRobotInputInvalid,     ///< q/q̇ not valid or of the wrong size: this robot k = 0
  kNonFiniteRobot,        ///< NaN/Inf in q, q̇ or the rated speed: this robot k = 0
  kNonFiniteEstimate,     ///< a valid human estimate with NaN/Inf: this robot k = 0
  kBadInput,              ///< non-finite time, temperatures not one per point: every robot k = 0
};
const char* to_string(SsmStatus s) noexcept;
const char* to_string(SsmReason r) noexcept;

struct SsmMonitorParams {
  SsmParams ssm;
  bool adaptive = true;   ///< eq. (2) with the fuzzy α; false: eq. (1) (constant S: ISO v_H, rated v_R)
  FuzzyRiskParams fuzzy;  ///< the rule base (kP08 reads the temperatures; kP03 does not)
  MultiRobotPolicy policy = MultiRobotPolicy::kPerRobot;
  double max_points_age_s = 0.1;  ///< a cloud older than this is stale (3 frames at 30 Hz, P08 L2300) — a choice
};

/// A robot the monitor watches: its model and its spheres (build_robot_spheres, or your own).
struct SsmRobot {
  robot::RobotModel model;
  std::vector<RobotSphere> spheres;
};

class SsmMonitor {
 public:
  /// The tracker's estimate of the closest human point for one robot (P08's LKF on P_H, eqs. (9)–(11)): fed back
  /// from this robot's previous Output::pair.human_point by the caller's filter.
  struct HumanEstimate {
    bool valid = false;                    ///< false: no estimate yet (ISO v_H and α = 1 are used)
    Vec3 position_m = Vec3::Zero();        ///< p̂_H, world
    Vec3 velocity_m_per_s = Vec3::Zero();  ///< ṗ̂_H, world
  };
  struct RobotInput {
    bool valid = true;  ///< false: no usable joint reading (k = 0)
    JointVector q;      ///< rad / m
    JointVector dq;     ///< rad/s / m/s
    /// v_R of eq. (1) (the robot's maximum speed, L2043), for the constant S (adaptive = false) and for S_ISO in the
    /// output; none: ‖ṗ_R‖, the closest point's current speed.
    std::optional<double> rated_speed_m_per_s;
    HumanEstimate human;
  };
  struct Input {
    double time_s = 0.0;
    std::array<RobotInput, kSsmMaxRobots> robots{};  ///< the first num_robots() are read
    std::span<const Vec3> points;                    ///< the human clusters' points, world, m (all people at once)
    std::span<const double> temperatures_C;  ///< one per point (P08); empty: every point a body point (cautious)
    double points_stamp_s = 0.0;             ///< when the cloud was taken (compared with time_s)
  };
  struct RobotOutput {
    ClosestPair pair;                    ///< eq. (8)
    Vec3 robot_velocity = Vec3::Zero();  ///< ṗ_R, eq. (12)
    PairSpeeds speeds;                   ///< eqs. (13)–(14), ḋ, ṗ_R·ṗ_H
    double temperature_C = 37.0;         ///< of P_H (37 when no temperatures are given)
    double alpha = 1.0;                  ///< the fuzzy factor (1 when adaptive = false)
    ProtectiveDistance protective;       ///< S as used (eq. (2), or eq. (1) when adaptive = false)
    double protective_iso_m = 0.0;       ///< S_ISO of eq. (1) for comparison (P03 Fig. 10)
    double warning_distance_m = 0.0;     ///< νS
    double own_speed_factor = 1.0;       ///< k(d) of this robot
    double speed_factor = 1.0;           ///< k after the multi-robot policy: what to apply
    SsmReason reason = SsmReason::kNone;
  };
  struct Output {
    std::array<RobotOutput, kSsmMaxRobots> robots{};
    double min_speed_factor = 1.0;
    int shared_from = -1;  ///< the robot whose k is shared (shared policies), else −1
    SsmStatus status = SsmStatus::kClear;
    SsmReason reason = SsmReason::kNone;  ///< the first robot's non-kNone reason, or the cloud's
  };

  static Status validate(const SsmMonitorParams& p);
  /// 1 … kSsmMaxRobots robots, each with 1 … kMaxRobotSpheres spheres on links 1 … dof. Builds the fuzzy table.
  static Result<SsmMonitor> create(const SsmMonitorParams& p, std::vector<SsmRobot> robots);

  /// One cycle (see the header comment). Per cycle: noexcept, allocation-free.
  SsmStatus step(const Input& in, Output& out) noexcept;

  int num_robots() const noexcept { return int(robots_.size()); }
  const SsmMonitorParams& params() const noexcept { return p_; }
  const WorldSpheres& spheres(int robot) const noexcept { return robots_[std::size_t(robot)].world; }
  const FuzzyRisk& fuzzy() const noexcept { return fuzzy_; }

 private:
  struct Robot {
    robot::RobotModel model;
    WorldSpheres world;
    robot::KinematicsData kd;
  };
  SsmMonitor(const SsmMonitorParams& p, std::vector<Robot> robots, FuzzyRisk fuzzy)
      : p_(p), robots_(std::move(robots)), fuzzy_(std::move(fuzzy)) {}

  SsmMonitorParams p_;
  std::vector<Robot> robots_;
  FuzzyRisk fuzzy_;
};

// =====================================================================================================================
// Path-preserving time scaling, eqs. (15)–(20)
// =====================================================================================================================

/// p5(t; T) of eqs. (15)–(16): the quintic through the pre-programmed points (q̃_i, q̃̇_i, q̃̈_i, t̃_i) — one quintic
/// per segment matching position, velocity and acceleration at both ends (C² at the waypoints; the seed says only
/// "quintic interpolation", L2259).
class QuinticPath {
 public:
  struct Waypoint {
    double t_s = 0.0;
    JointVector q, dq, ddq;  ///< dq, ddq empty: zero
  };
  /// At least two waypoints, strictly increasing times, one size. Not real-time.
  static Result<QuinticPath> create(std::vector<Waypoint> waypoints);
  /// q = p5(t), q̇ = p4(t), q̈ = p5''(t); t clamped to [start, end] (and q̇ = q̈ = 0 outside). Per cycle.
  void eval(double t, JointVector& q, JointVector& dq, JointVector& ddq) const noexcept;
  double start_s() const noexcept { return t_.front(); }
  double end_s() const noexcept { return t_.back(); }
  int dof() const noexcept { return dof_; }

 private:
  using Coeffs = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxDof>;
  std::vector<double> t_;
  std::vector<Coeffs> c_;  ///< per segment: row k = coefficient of (t − t_i)^k, one column per joint
  int dof_ = 0;
};

struct TimeScalingParams {
  double control_period_s = 0.02;  ///< T_c: P08's lab robot takes joint references at 50 Hz (L2294) — a reading
  double max_k_rise_per_s = 2.0;   ///< k rises by at most this per second (0 → 1 in 0.5 s) — a choice; +inf: none
  double max_k_fall_per_s = 12.5;  ///< falls by at most this: 1/T_S (L1008), 1 → 0 within T_S — a choice; +inf: none
};
Status validate(const TimeScalingParams& p);

enum class TimeScalingReason : std::uint8_t {
  kNone,
  kNonFiniteFactor,  ///< the demanded k was NaN/Inf: taken as 0 (the applied k falls at the fall rate)
  kFinished,         ///< τ reached the end of the path: q holds the last point
};

/// The scaled time τ of eq. (18) and the rate-limited k; with a QuinticPath, the joint command.
class PathTimeScaler {
 public:
  struct Output {
    JointVector q, dq, ddq;  ///< q_h = p5(τ_h), q̇_h = p4(τ_h) k_h (eq. (20)), q̈_h = p5''(τ_h) k_h² + p4(τ_h) k̇_h
    double tau_s = 0.0;      ///< τ_h
    double k = 1.0;          ///< k_h as applied (rate-limited, in [0, 1])
    TimeScalingReason reason = TimeScalingReason::kNone;
  };
  /// The path is copied; τ starts at its start. Check validate(params) first (invalid params: every k is 0).
  PathTimeScaler(QuinticPath path, const TimeScalingParams& params = {});
  /// One control period with the demanded k (from SsmMonitor): outputs sample h, then τ_{h+1} = τ_h + k_h T_c.
  /// Per cycle.
  void step(double k_demand, Output& out) noexcept;
  /// Back to τ = tau_s (clamped to the path) with k = k0.
  void reset(double tau_s, double k0 = 0.0) noexcept;
  double tau_s() const noexcept { return tau_; }
  const QuinticPath& path() const noexcept { return path_; }

 private:
  QuinticPath path_;
  TimeScalingParams p_;
  bool params_ok_ = false;
  double tau_ = 0.0;
  double k_ = 0.0;  ///< k_{h−1}; starts at 0 (a robot at rest starts along the rise ramp)
};

}  // namespace cellmate::safety
