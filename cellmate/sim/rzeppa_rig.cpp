// cellmate/sim/rzeppa_rig.cpp — see rzeppa_rig.hpp.
#include "cellmate/sim/rzeppa_rig.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cellmate/core/se3.hpp"
#include "cellmate/sim/cell_world.hpp"

namespace cellmate::sim {
namespace {

// Below S by this much, a released ball that was not captured counts as dropped (m).
constexpr double kDropBelow = 0.2;
// The cage counts as open within this of open_stop (rad).
constexpr double kOpenWindow = 0.1;
// Unlatching: the articulation must be this small (rad) ...
constexpr double kUnlatchAngle = 0.05;
// Pulled this far beyond the clearance out along the axis (at ψ ≈ 0) the cage lets the housing go: 2 mm, 40 N
// through the axial spring — more than a servo's settling, less than τ_s's 70 N (the disconnect of step 3).
constexpr double kUnlatchPull = 0.002;  // m
// The bore's lead-in (a chamfer): the housing enters the inserting state only with its centre within clearance +
// kLeadIn of the tool axis, and the lateral clearance narrows linearly from clearance + kLeadIn at s = −insert_depth
// to clearance at s = 0, so that an entry a few millimetres off the axis is guided in instead of meeting a step; a
// housing passing by farther off the axis is not engaged at all.
constexpr double kLeadIn = 0.004;  // m

Vec3 v3(const mjtNum* p) { return Vec3(p[0], p[1], p[2]); }
Mat3 m3(const mjtNum* p) {
  Mat3 r;
  r << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
  return r;
}

/// The dead-zone spring on v (the sprung part of d) with damping on its rate w, both zero inside the clearance c.
Vec3 spring(const Vec3& v, const Vec3& w, double k, double b, double c) {
  const double n = v.norm();
  if (!(n > c)) return Vec3::Zero();
  return -k * (n - c) * (v / n) - b * w;
}

}  // namespace

const char* to_string(RigState s) noexcept {
  switch (s) {
    case RigState::kFree:
      return "free";
    case RigState::kInserting:
      return "inserting";
    case RigState::kLatched:
      return "latched";
  }
  return "?";
}

Result<RzeppaRig> RzeppaRig::create(const CellWorld& world, const io::ObjectSpec& spec) {
  if (spec.kind != io::ObjectKind::kRzeppaRig)
    return make_error(ErrorCode::kInvalidArgument, "rig: object '" + spec.id + "' is not a rzeppa_rig");
  if (spec.held_by.size() != 1)
    return make_error(ErrorCode::kInvalidArgument, "rig: '" + spec.id + "' must be held by exactly one robot");
  RzeppaRig rig;
  rig.spec_ = spec.rzeppa;
  rig.id_ = spec.id;
  rig.mass_ = spec.mass;
  for (std::size_t r = 0; r < world.robots().size(); ++r)
    if (world.robots()[r].id == spec.held_by.front()) rig.robot_ = int(r);
  if (rig.robot_ < 0)
    return make_error(ErrorCode::kInvalidArgument,
                      "rig: '" + spec.id + "': no robot '" + spec.held_by.front() + "' in the world");
  const CellRobot& cr = world.robots()[std::size_t(rig.robot_)];
  rig.link_body_ = cr.binding.body_id.back();
  rig.tool_site_ = cr.binding.tool_site;
  if (rig.tool_site_ < 0) return make_error(ErrorCode::kInternal, "rig: robot '" + cr.id + "' has no tool site");
  const mjModel* m = world.world().model();
  for (const std::string& b : rig.spec_.balls) {
    Ball ball;
    ball.id = b;
    const CellObject* o = world.object(b);
    if (o == nullptr || o->qpos_adr < 0)
      return make_error(ErrorCode::kInvalidArgument, "rig: ball '" + b + "' is not a free body of the world");
    ball.body = o->body_id, ball.qpos = o->qpos_adr, ball.dof = o->dof_adr;
    ball.geom = m->body_geomnum[ball.body] > 0 ? m->body_geomadr[ball.body] : -1;
    ball.mass = m->body_mass[ball.body];
    ball.last_z = world.world().data()->xpos[3 * ball.body + 2];
    rig.balls_.push_back(ball);
  }
  const std::optional<Iso3> pose = world.object_pose(spec.id);
  if (!pose) return make_error(ErrorCode::kInternal, "rig: no body '" + spec.id + "'");
  rig.truth_.W_T_S = *pose;
  rig.truth_.radius_m = rig.spec_.radius;
  rig.truth_.captured.reserve(rig.balls_.size());
  rig.truth_.dropped.reserve(rig.balls_.size());
  return rig;
}

Vec3 RzeppaRig::flange_com() const noexcept { return Vec3(0, 0, 0.5 * (spec_.radius + spec_.housing_radius)); }

int RzeppaRig::ball_index(std::string_view item_id) const noexcept {
  for (std::size_t i = 0; i < balls_.size(); ++i)
    if (balls_[i].id == item_id) return int(i);
  return -1;
}

void RzeppaRig::add_event(double t, const char* text) noexcept {
  if (n_events_ >= kMaxEvents) {
    ++events_dropped_;
    return;
  }
  RigEvent& e = events_[std::size_t(n_events_++)];
  e.t_s = t;
  std::snprintf(e.text.data(), e.text.size(), "%s", text);
}

void RzeppaRig::pre_step(mjModel_* m, mjData_* d, double t, const RigHands& hands) noexcept {
  const io::RzeppaSpec& z = spec_;
  RzeppaRigTruth& tr = truth_;
  const double dt = last_t_ >= 0 && t > last_t_ ? t - last_t_ : m->opt.timestep;
  last_t_ = t;
  const Vec3 S = tr.W_T_S.translation();
  const Mat3 RS = tr.W_T_S.linear();
  const Vec3 ex = RS.col(0), ey = RS.col(1), ez = RS.col(2);

  // The flange and the housing centre, and their velocities.
  const Vec3 pf = v3(d->site_xpos + 3 * tool_site_);
  const Mat3 Rf = m3(d->site_xmat + 9 * tool_site_);
  const Vec3 H = pf + z.radius * Rf.col(2);
  mjtNum vel[6];
  mj_objectVelocity(m, d, mjOBJ_SITE, tool_site_, vel, 0);
  const Vec3 w(vel[0], vel[1], vel[2]), vf(vel[3], vel[4], vel[5]);
  const Vec3 vH = vf + w.cross(H - pf);

  const Vec3 dW = H - S;
  const Vec3 dS = RS.transpose() * dW;
  const double s = dS.z();
  const Vec3 e = pf - S;
  tr.psi_rad = std::atan2(e.dot(ey), -e.dot(ez));
  tr.beta_rad = std::asin(std::clamp(e.dot(ex) / z.radius, -1.0, 1.0));
  tr.W_d = dW;

  // States.
  char buf[96];
  const double lateral = std::hypot(dS.x(), dS.y());
  if (tr.state == RigState::kFree && s >= -z.insert_depth && lateral < z.clearance + kLeadIn) {
    tr.state = RigState::kInserting;
    if (tr.engaged_s < 0) tr.engaged_s = t;
    add_event(t, "rig: engaged");
  }
  if (tr.state == RigState::kInserting && s >= 0) {
    tr.state = RigState::kLatched;
    if (tr.latched_s < 0) tr.latched_s = t;
    add_event(t, "rig: latched");
  }
  if (tr.state == RigState::kLatched && std::abs(tr.psi_rad) < kUnlatchAngle && std::abs(tr.beta_rad) < kUnlatchAngle &&
      s < -(z.clearance + kUnlatchPull)) {
    tr.state = RigState::kInserting;
    add_event(t, "rig: unlatched");
  }
  if (tr.state == RigState::kInserting && (s < -z.insert_depth || (s < 0 && lateral > z.clearance + kLeadIn + 0.01))) {
    tr.state = RigState::kFree;
    add_event(t, "rig: disengaged");
  }

  // The engagement spring at H.
  Vec3 F = Vec3::Zero();
  if (tr.state != RigState::kFree) {
    const Vec3 vS = RS.transpose() * vH;
    Vec3 fS;
    if (tr.state == RigState::kInserting) {
      // Across the axis with the lead-in's clearance; along it only once the tool bottoms (s > 0).
      const double c_lat = z.clearance + kLeadIn * std::clamp(-s / z.insert_depth, 0.0, 1.0);
      fS = spring(Vec3(dS.x(), dS.y(), 0), Vec3(vS.x(), vS.y(), 0), z.stiffness, z.damping, c_lat);
      if (s > 0) fS += spring(Vec3(0, 0, dS.z()), Vec3(0, 0, vS.z()), z.stiffness, z.damping, z.clearance);
    } else {
      fS = spring(dS, vS, z.stiffness, z.damping, z.clearance);
    }
    F = RS * fS;
  }
  // Stops and the jam: moments about x (latched only).
  if (jam_pending_) {
    jam_pending_ = false;
    tr.jammed = true;
    tr.jammed_s = t;
    tr.jam_psi_rad = tr.psi_rad;
    tr.unblock_accum_s = 0.0;
    std::snprintf(buf, sizeof buf, "rig: jammed at psi %.3f rad", tr.psi_rad);
    add_event(t, buf);
  }
  double Mx = 0.0;
  if (tr.state == RigState::kLatched) {
    if (tr.psi_rad > z.close_stop) Mx -= z.stop_stiffness * (tr.psi_rad - z.close_stop);
    if (tr.psi_rad < z.open_stop) Mx -= z.stop_stiffness * (tr.psi_rad - z.open_stop);
    if (tr.jammed) Mx -= z.jam_stiffness * (tr.psi_rad - tr.jam_psi_rad);
  }
  const Vec3 M = Mx * ex;

  // The operator's hands: guiding spring at G, unblocking taps near S, work.
  Vec3 Fh = Vec3::Zero();
  const Vec3 G = H + Rf * z.grip;
  if (hands.valid) {
    const int hi = std::clamp(hands.guide_hand, 0, 1);
    const Vec3 hand = hands.hand[std::size_t(hi)];
    const Vec3 v_hand = have_last_hand_ ? Vec3((hand - last_hand_[hi]) / dt) : Vec3::Zero();
    if (hands.guiding) {
      const Vec3 vG = vf + w.cross(G - pf);
      Fh = z.hand_stiffness * (hand - G) + z.hand_damping * (v_hand - vG);
      const double n = Fh.norm();
      if (n > z.hand_force_limit) Fh *= z.hand_force_limit / n;
      tr.guide_work_J += std::abs(Fh.dot(v_hand)) * dt;
      tr.guide_force_distance_J += Fh.norm() * (have_last_hand_ ? (hand - last_hand_[hi]).norm() : 0.0);
      tr.guide_time_s += dt;
    }
    if (tr.jammed) {
      const double near = std::min((hands.hand[0] - S).norm(), (hands.hand[1] - S).norm());
      if (near < z.unblock_distance) tr.unblock_accum_s += dt;
      if (tr.unblock_accum_s >= z.unblock_time) {
        tr.jammed = false;
        tr.freed_s = t;
        add_event(t, "rig: jam freed");
      }
    }
    last_hand_[0] = hands.hand[0], last_hand_[1] = hands.hand[1];
    have_last_hand_ = true;
  }
  tr.W_f_hand = Fh;

  // Apply on the last link at its COM: forces at H and G, plus the moment about x.
  const Vec3 com = v3(d->xipos + 3 * link_body_);
  const Vec3 f_tot = F + Fh;
  const Vec3 m_com = (H - com).cross(F) + (G - com).cross(Fh) + M;
  for (int i = 0; i < 3; ++i)
    d->xfrc_applied[6 * link_body_ + i] = f_tot[i], d->xfrc_applied[6 * link_body_ + 3 + i] = m_com[i];
  tr.W_f_H = f_tot;
  tr.W_m_H = (G - H).cross(Fh) + M;
  // The arm's work on the joint (for a manual baseline: what an operator would do instead): against the rig's
  // engagement, stops and jam (not the hand), and lifting the joint's weight (its centre's rises).
  tr.rig_work_J += (std::abs(F.dot(vH)) + std::abs(M.dot(w))) * dt;
  if (have_last_H_ && H.z() > last_H_z_) tr.lift_work_J += mass_ * 9.81 * (H.z() - last_H_z_);
  last_H_z_ = H.z(), have_last_H_ = true;
  tr.S_f_H = RS.transpose() * tr.W_f_H;
  tr.S_m_H = RS.transpose() * tr.W_m_H;
  tr.peak_force_N = std::max(tr.peak_force_N, tr.W_f_H.norm());
  tr.peak_moment_Nm = std::max(tr.peak_moment_Nm, tr.W_m_H.norm());

  // Balls.
  mjtNum qf[4], rf[9];
  for (int i = 0; i < 9; ++i) rf[i] = d->site_xmat[9 * tool_site_ + i];
  mju_mat2Quat(qf, rf);
  const Vec3 opening = tr.W_T_S * z.opening;
  const bool open = tr.state == RigState::kLatched && std::abs(tr.psi_rad - z.open_stop) < kOpenWindow;
  for (std::size_t i = 0; i < balls_.size(); ++i) {
    Ball& b = balls_[i];
    mjtNum* q = d->qpos + b.qpos;
    if (b.captured) {
      const Vec3 p = pf + Rf * b.F_p;
      mjtNum qw[4];
      mju_mulQuat(qw, qf, b.F_q.data());
      for (int k = 0; k < 3; ++k) q[k] = p[k];
      for (int k = 0; k < 4; ++k) q[3 + k] = qw[k];
      for (int k = 0; k < 6; ++k) d->qvel[b.dof + k] = 0.0;
      continue;
    }
    const Vec3 p(q[0], q[1], q[2]);
    const bool carried = hands.valid && hands.carried_ball == int(i);
    if (carried) {
      b.ever_carried = true;
      if (p.z() > b.last_z) tr.ball_lift_work_J += b.mass * 9.81 * (p.z() - b.last_z);
    }
    b.last_z = p.z();
    if (carried) continue;
    if (open && (p - opening).norm() < z.capture_distance) {
      b.captured = true;
      b.F_p = Rf.transpose() * (p - pf);
      mjtNum qinv[4];
      mju_negQuat(qinv, qf);
      mju_mulQuat(b.F_q.data(), qinv, q + 3);
      if (b.geom >= 0) m->geom_contype[b.geom] = 0, m->geom_conaffinity[b.geom] = 0;
      for (int k = 0; k < 6; ++k) d->qvel[b.dof + k] = 0.0;
      ++captures_;
      tr.captured.push_back({int(i), t});  // reserved at create(): no allocation
      std::snprintf(buf, sizeof buf, "rig: ball %.40s captured (%d of %d)", b.id.c_str(), captures_,
                    int(balls_.size()));
      add_event(t, buf);
      if (z.jam_ball > 0 && captures_ == z.jam_ball) jam_pending_ = true;
      continue;
    }
    if (b.ever_carried && !b.dropped && p.z() < S.z() - kDropBelow) {
      b.dropped = true;
      tr.dropped.push_back(int(i));
      std::snprintf(buf, sizeof buf, "rig: ball %.40s dropped", b.id.c_str());
      add_event(t, buf);
    }
  }
}

}  // namespace cellmate::sim
