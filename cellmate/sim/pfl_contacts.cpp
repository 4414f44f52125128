// cellmate/sim/pfl_contacts.cpp — see pfl_contacts.hpp.
#include "cellmate/sim/pfl_contacts.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellmate/core/geometry.hpp"

namespace cellmate::sim {
namespace {

using safety::AvatarPart;
using safety::BodyRegion;
using safety::ContactKind;

constexpr double kPflNaN = std::numeric_limits<double>::quiet_NaN();

// ISO/TS 15066:2016 Annex A, Table A.3 (body model for the transfer of energy): effective spring constant K (N/mm,
// stored in N/m) and effective mass m_H (kg) per body region, in safety::BodyRegion order. The standard is not free.
// K: skull/forehead 150, face 75, neck 50, back/shoulders 35, chest 25, abdomen 10 N/mm agree with a public
// reference page (inmotion "ISO/TS 15066 body region force limits", found with the search tool); pelvis 25, upper
// arms 30, lower arms 40, hands 75, thighs 50, lower legs 60 N/mm are as widely quoted but were not checked
// against any source here: UNVERIFIED. m_H: chest, abdomen, pelvis 40, thighs and lower legs 75, upper arms 3,
// lower arms 2, hands 0.6, neck 1.2 kg agree with one public code transcription (a Python array "Based on ISO/TS
// 15066 for 75 kg", not citable); skull/forehead and face 4.4 kg each (that transcription sums them, 8.8) and
// back/shoulders 40 kg: UNVERIFIED.
constexpr std::array<BodyModelRow, safety::kBodyRegionCount> kBodyModel{{
    {150e3, 4.4},  // skull and forehead
    {75e3, 4.4},   // face
    {50e3, 1.2},   // neck
    {35e3, 40.0},  // back and shoulders
    {25e3, 40.0},  // chest
    {10e3, 40.0},  // abdomen
    {25e3, 40.0},  // pelvis
    {30e3, 3.0},   // upper arms and elbow joints
    {40e3, 2.0},   // lower arms and wrist joints
    {75e3, 0.6},   // hands and fingers
    {50e3, 75.0},  // thighs and knees
    {60e3, 75.0},  // lower legs
}};

Vec3 pfl_vec(const mjtNum* p) { return {p[0], p[1], p[2]}; }
Mat3 pfl_mat(const mjtNum* r) {  // MuJoCo's row-major 3×3
  Mat3 R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = r[3 * i + j];
  return R;
}

// A capsule or sphere geom as its axis segment a → b (+z of the geom) and radius.
void pfl_axis(const mjModel* m, const mjData* d, int g, Vec3& a, Vec3& b, double& r) {
  const Vec3 c = pfl_vec(d->geom_xpos + 3 * g);
  const Vec3 z(d->geom_xmat[9 * g + 2], d->geom_xmat[9 * g + 5], d->geom_xmat[9 * g + 8]);
  const double half = m->geom_type[g] == mjGEOM_CAPSULE ? m->geom_size[3 * g + 1] : 0.0;
  a = c - half * z, b = c + half * z, r = m->geom_size[3 * g];
}

// Velocity (world, m/s) of the world point p carried by body `body`.
Vec3 pfl_point_velocity(const mjModel* m, const mjData* d, int body, const Vec3& p) {
  mjtNum v6[6];
  mj_objectVelocity(m, d, mjOBJ_XBODY, body, v6, 0);  // [ω; v] at the body frame's origin, world axes
  const Vec3 w(v6[0], v6[1], v6[2]), v(v6[3], v6[4], v6[5]);
  return v + w.cross(p - pfl_vec(d->xpos + 3 * body));
}

bool pfl_pins(int type) {
  return type == mjGEOM_PLANE || type == mjGEOM_SPHERE || type == mjGEOM_CAPSULE || type == mjGEOM_ELLIPSOID ||
         type == mjGEOM_CYLINDER || type == mjGEOM_BOX;
}

// Per part, what this check found.
struct PflPartAcc {
  double mujoco = 0.0, spring = 0.0, best = -1.0, depth = 0.0;
  Vec3 point = Vec3::Zero(), normal = Vec3::Zero();  // of the largest contribution; normal from robot to part
  int robot_body = -1;
};

}  // namespace

std::span<const BodyModelRow, safety::kBodyRegionCount> body_model_table() noexcept { return kBodyModel; }

const char* to_string(PflForceSource s) noexcept {
  switch (s) {
    case PflForceSource::kMuJoCo:
      return "mujoco";
    case PflForceSource::kSpringModel:
      return "spring_model";
    case PflForceSource::kImpactModel:
      return "impact_model";
  }
  return "?";
}

void PflContactSampler::setup(const mjModel* m, const HumanBinding& human, const std::vector<int>& robot_of_body) {
  const std::size_t ng = std::size_t(m->ngeom);
  part_of_geom_.assign(ng, -1);
  robot_of_geom_.assign(ng, -1);
  seen_.assign(ng, 0);
  robot_capsules_.clear();
  env_geoms_.clear();
  for (int i = 0; i < kHumanSegmentCount; ++i) {
    part_geom_[std::size_t(i)] = human.geom[std::size_t(i)];
    if (human.geom[std::size_t(i)] >= 0 && human.geom[std::size_t(i)] < m->ngeom)
      part_of_geom_[std::size_t(human.geom[std::size_t(i)])] = std::int8_t(i);
  }
  for (int g = 0; g < m->ngeom; ++g) {
    const int body = m->geom_bodyid[g];
    const int r = std::size_t(body) < robot_of_body.size() ? robot_of_body[std::size_t(body)] : -1;
    robot_of_geom_[std::size_t(g)] = r;
    if (r >= 0) {
      if (m->geom_type[g] == mjGEOM_CAPSULE || m->geom_type[g] == mjGEOM_SPHERE) robot_capsules_.push_back(g);
    } else if (part_of_geom_[std::size_t(g)] < 0 && (m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0) &&
               pfl_pins(m->geom_type[g])) {
      env_geoms_.push_back(g);  // as built: a sleeping object's contype is 0 only while it sleeps (sleep.hpp)
    }
  }
  contact_since_.fill(kPflNaN);
  prev_t_ = -1.0;
  n_samples_ = 0;
  report_.reset();
  counts_ = PflSampleCounts{};
  worst_ = PflSample{};
  worst_t_ = kPflNaN;
  bound_ = true;
}

int PflContactSampler::sample(const mjModel* m, const mjData* d, double t) noexcept {
  n_samples_ = 0;
  if (!bound_) return 0;
  std::array<PflPartAcc, kHumanSegmentCount> acc{};
  // 1. MuJoCo's contacts of an avatar geom with a robot geom.
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.exclude != 0 || c.efc_address < 0 || c.geom1 < 0 || c.geom2 < 0) continue;
    const int p1 = part_of_geom_[std::size_t(c.geom1)], p2 = part_of_geom_[std::size_t(c.geom2)];
    if ((p1 >= 0) == (p2 >= 0)) continue;
    const int part = p1 >= 0 ? p1 : p2, other = p1 >= 0 ? c.geom2 : c.geom1;
    if (robot_of_geom_[std::size_t(other)] < 0) continue;
    seen_[std::size_t(other)] = std::uint16_t(seen_[std::size_t(other)] | (1u << part));
    mjtNum f[6];
    mj_contactForce(m, d, i, f);  // contact frame: f[0] along the normal, geom1 → geom2
    const double fn = std::max(0.0, double(f[0]));
    PflPartAcc& a = acc[std::size_t(part)];
    a.mujoco += fn;
    a.depth = std::max(a.depth, -double(c.dist));
    if (fn > a.best) {
      a.best = fn;
      a.point = pfl_vec(c.pos);
      const Vec3 n = pfl_vec(c.frame);
      a.normal = p2 >= 0 ? n : Vec3(-n);  // from the robot geom to the part
      a.robot_body = m->geom_bodyid[other];
    }
  }
  // 2. Capsule pairs that interpenetrate without a MuJoCo contact: the spring model.
  for (int part = 0; part < kHumanSegmentCount; ++part) {
    const int hg = part_geom_[std::size_t(part)];
    if (hg < 0 || (m->geom_type[hg] != mjGEOM_CAPSULE && m->geom_type[hg] != mjGEOM_SPHERE)) continue;
    Vec3 h0, h1;
    double hr;
    pfl_axis(m, d, hg, h0, h1, hr);
    for (int g : robot_capsules_) {
      if (seen_[std::size_t(g)] & (1u << part)) continue;
      Vec3 r0, r1;
      double rr;
      pfl_axis(m, d, g, r0, r1, rr);
      const SegmentDistance sd = segment_distance(h0, h1, r0, r1);
      const double depth = hr + rr - sd.distance;
      if (!(depth > 0.0)) continue;
      PflPartAcc& a = acc[std::size_t(part)];
      // K of the part's region at the contact point (the torso's two regions differ: 10 vs 25 N/mm).
      const double K = kBodyModel[std::size_t(safety::region_of(AvatarPart(part), sd.s))].spring_N_per_m;
      const double f = K * depth;
      a.spring += f;
      a.depth = std::max(a.depth, depth);
      if (f > a.best) {
        a.best = f;
        const Vec3 n = sd.c1 - sd.c2;  // robot axis → avatar axis
        const double nn = n.norm();
        a.normal = nn > 1e-12 ? Vec3(n / nn) : Vec3::Zero();
        a.point = sd.c2 + rr * a.normal;  // on the robot capsule's surface
        a.robot_body = m->geom_bodyid[g];
      }
    }
  }
  for (int g : robot_capsules_) seen_[std::size_t(g)] = 0;
  for (int i = 0; i < d->ncon; ++i) {  // the non-capsule robot geoms marked in step 1
    const mjContact& c = d->contact[i];
    if (c.geom1 >= 0) seen_[std::size_t(c.geom1)] = 0;
    if (c.geom2 >= 0) seen_[std::size_t(c.geom2)] = 0;
  }
  // 3. One sample per part in contact.
  const double dt_prev = prev_t_ >= 0.0 ? t - prev_t_ : 0.0;
  for (int part = 0; part < kHumanSegmentCount; ++part) {
    const std::size_t k = std::size_t(part);
    const int hg = part_geom_[k];
    if (hg < 0) continue;
    const Vec3 c_now = pfl_vec(d->geom_xpos + 3 * hg);
    const Mat3 R_now = pfl_mat(d->geom_xmat + 9 * hg);
    const PflPartAcc& a = acc[k];
    if (a.best < 0.0) {
      contact_since_[k] = kPflNaN;
    } else {
      if (std::isnan(contact_since_[k])) contact_since_[k] = t;
      PflSample& s = samples_[std::size_t(n_samples_++)];
      s = PflSample{};
      s.part = AvatarPart(part);
      s.mujoco_force_N = a.mujoco;
      s.spring_force_N = a.spring;
      s.penetration_m = a.depth;
      s.duration_s = t - contact_since_[k];
      // Where along the part's capsule (first end a = centre − half·z, as human_mjcf builds it).
      double along = 0.0;
      if (m->geom_type[hg] == mjGEOM_CAPSULE && m->geom_size[3 * hg + 1] > 0.0) {
        const Vec3 z = R_now.col(2);
        const double half = m->geom_size[3 * hg + 1];
        along = ((a.point - (c_now - half * z)).dot(z)) / (2.0 * half);
      }
      const BodyRegion region = safety::region_of(s.part, along);
      // Approach speed: robot point minus avatar point (the part's motion since the last check), along the normal.
      Vec3 v_r = a.robot_body >= 0 ? pfl_point_velocity(m, d, a.robot_body, a.point) : Vec3::Zero();
      Vec3 v_h = Vec3::Zero();
      if (dt_prev > 0.0) {
        const Vec3 p_then = prev_pos_[k] + prev_rot_[k] * (R_now.transpose() * (a.point - c_now));
        v_h = (a.point - p_then) / dt_prev;
      }
      s.approach_speed_mps = std::max(0.0, (v_r - v_h).dot(a.normal));
      s.robot_speed_mps = v_r.dot(a.normal);
      s.robot_approaching = s.robot_speed_mps > kRobotApproach_mps;
      s.robot = a.robot_body >= 0 ? robot_of_geom_[std::size_t(m->body_geomadr[a.robot_body])] : -1;
      // Pinned: the part also touches a geom of neither a robot nor the avatar (a sleeping object's contype is 0
      // while it rests, sleep.hpp: it is tested all the same, env_geoms_ is the list as built).
      mjContact buf[mjMAXCONPAIR];
      const double rb_h = m->geom_rbound[hg];
      for (int g : env_geoms_) {
        if (m->geom_type[g] != mjGEOM_PLANE &&
            (pfl_vec(d->geom_xpos + 3 * g) - c_now).norm() > rb_h + m->geom_rbound[g] + kPinMargin_m)
          continue;
        const int t1 = m->geom_type[g] <= m->geom_type[hg] ? g : hg, t2 = t1 == g ? hg : g;
        const mjfCollision fn = mjCOLLISIONFUNC[m->geom_type[t1]][m->geom_type[t2]];
        if (fn == nullptr) continue;
        const int n = fn(m, d, buf, t1, t2, kPinMargin_m);
        for (int j = 0; j < n && !s.pinned; ++j) s.pinned = buf[j].dist < kPinMargin_m;
        if (s.pinned) break;
      }
      const BodyModelRow& body = kBodyModel[std::size_t(region)];
      s.impact_force_N = s.approach_speed_mps * std::sqrt(body.effective_mass_kg * body.spring_N_per_m);
      const bool quasi_static = s.pinned || s.duration_s > kQuasiStaticAfter_s;
      double force = a.mujoco + a.spring;
      s.source = a.mujoco >= a.spring ? PflForceSource::kMuJoCo : PflForceSource::kSpringModel;
      if (!quasi_static && s.impact_force_N > force) force = s.impact_force_N, s.source = PflForceSource::kImpactModel;
      s.contact.region = region;
      s.contact.kind = quasi_static ? ContactKind::kQuasiStatic : ContactKind::kTransient;
      s.contact.force_N = force;
      s.contact.pressure_input = safety::PressureInput::kNone;
      safety::check_contact(s.contact, s.check);
      report_.record(s.check, t);
      ++counts_.samples;
      if (s.source == PflForceSource::kMuJoCo) ++counts_.mujoco;
      if (s.source == PflForceSource::kSpringModel) ++counts_.spring;
      if (s.source == PflForceSource::kImpactModel) ++counts_.impact;
      if (quasi_static)
        ++counts_.quasi_static;
      else
        ++counts_.transient;
      if (s.pinned) ++counts_.pinned;
      if (s.robot_approaching) ++counts_.robot_approaching;
      if (s.robot_approaching && s.check.status == safety::PflStatus::kViolation)
        ++counts_.violations_robot_approaching;
      if (std::isfinite(force)) counts_.max_force_N = std::max(counts_.max_force_N, force);
      if (std::isnan(worst_t_) || s.check.ratio > worst_.check.ratio) worst_ = s, worst_t_ = t;
    }
    prev_pos_[k] = c_now;
    prev_rot_[k] = R_now;
  }
  prev_t_ = t;
  return n_samples_;
}

nlohmann::json pfl_summary_json(const PflContactSampler& sampler) {
  using nlohmann::json;
  const safety::PflReport& r = sampler.report();
  const PflSampleCounts& c = sampler.counts();
  const auto number = [](double x) { return std::isfinite(x) ? json(x) : std::isinf(x) ? json("inf") : json(nullptr); };
  json regions = json::array();
  for (int i = 0; i < safety::kBodyRegionCount; ++i) {
    const safety::PflRegionStats& s = r.regions()[std::size_t(i)];
    if (s.checks == 0) continue;
    regions.push_back({{"region", safety::to_string(BodyRegion(i))},
                       {"checks", s.checks},
                       {"violations", s.violations},
                       {"invalid", s.invalid},
                       {"max_force_N", s.max_force_N},
                       {"max_ratio", number(s.max_ratio)},
                       {"worst_reason", s.violations > 0 ? json(safety::to_string(s.worst_reason)) : json(nullptr)},
                       {"first_violation_s", number(s.first_violation_s)},
                       {"last_violation_s", number(s.last_violation_s)}});
  }
  const std::optional<BodyRegion> worst = r.worst_region();
  json worst_sample = nullptr;
  if (std::isfinite(sampler.worst_time_s())) {
    const PflSample& w = sampler.worst();
    worst_sample = {{"t", sampler.worst_time_s()},
                    {"part", safety::to_string(w.part)},
                    {"region", safety::to_string(w.contact.region)},
                    {"kind", safety::to_string(w.contact.kind)},
                    {"force_N", w.contact.force_N},
                    {"ratio", number(w.check.ratio)},
                    {"status", safety::to_string(w.check.status)},
                    {"source", to_string(w.source)},
                    {"mujoco_force_N", w.mujoco_force_N},
                    {"spring_force_N", w.spring_force_N},
                    {"impact_force_N", w.impact_force_N},
                    {"pinned", w.pinned},
                    {"approach_speed_mps", w.approach_speed_mps},
                    {"robot_speed_mps", w.robot_speed_mps},
                    {"penetration_m", w.penetration_m},
                    {"duration_s", w.duration_s},
                    {"robot", w.robot}};
  }
  return {
      {"checks", r.checks()},
      {"violations", r.violations()},
      {"invalid", r.invalid()},
      {"force_source", {{"mujoco", c.mujoco}, {"spring_model", c.spring}, {"impact_model", c.impact}}},
      {"transient", c.transient},
      {"quasi_static", c.quasi_static},
      {"pinned", c.pinned},
      {"robot_approaching", {{"samples", c.robot_approaching}, {"violations", c.violations_robot_approaching}}},
      {"max_force_N", c.max_force_N},
      {"worst_region", worst ? json(safety::to_string(*worst)) : json(nullptr)},
      {"regions", regions},
      {"worst_sample", worst_sample},
      {"pressure_checked", false},
      {"model",
       "one sample per avatar part touching a robot, every 10 physics steps; force: MuJoCo's normal contact force, "
       "or K_region x penetration where only the capsules overlap (ISO/TS 15066 Table A.3); transient: at least "
       "v_rel x sqrt(m_H K); quasi-static when pinned against a non-robot geom or in contact > 0.5 s; "
       "robot_approaching: the robot's contact point moving towards the part faster than 0.01 m/s (the kinematic "
       "avatar may push a stopped robot away); no contact area, pressure not checked (cellmate/sim/pfl_contacts.hpp)"},
      {"not_a_safety_certification",
       "a validation aid from the simulator's ground truth; not a certified safety function (ISO 13849)"}};
}

}  // namespace cellmate::sim
