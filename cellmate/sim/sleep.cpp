// cellmate/sim/sleep.cpp — see sleep.hpp.
#include "cellmate/sim/sleep.hpp"

#include <mujoco/mujoco.h>

#include <cmath>

#include "cellmate/core/geometry.hpp"

namespace cellmate::sim {
namespace {

// A capsule (segment a–b, radius r) that contains geom g: exact for a sphere or a capsule, a cylinder's axis with
// its radius, a box's longest axis with the half-diagonal of its cross-section; any other type its bounding sphere.
void hull(const mjModel* m, const mjData* d, int g, Vec3& a, Vec3& b, double& r) noexcept {
  const double* s = m->geom_size + 3 * g;
  const double* x = d->geom_xmat + 9 * g;  // row-major: column k is the geom's axis k in the world
  const Vec3 c(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  int axis = 2;
  double half = 0.0;
  switch (m->geom_type[g]) {
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER:
      half = s[1], r = s[0];
      break;
    case mjGEOM_BOX:
      axis = s[0] >= s[1] && s[0] >= s[2] ? 0 : (s[1] >= s[2] ? 1 : 2);
      half = s[axis];
      r = std::hypot(s[(axis + 1) % 3], s[(axis + 2) % 3]);
      break;
    default:
      r = m->geom_rbound[g];
      break;
  }
  const Vec3 u(x[axis], x[3 + axis], x[6 + axis]);
  a = c - half * u, b = c + half * u;
}

}  // namespace

SleepManager::SleepManager(const mjModel* m, std::vector<int> free_bodies, const SleepOptions& options)
    : opt_(options), body_obj_(std::size_t(m->nbody), -1) {
  for (int b : free_bodies) {
    Obj o;
    o.body = b;
    const int j = m->body_jntadr[b];
    o.qadr = m->jnt_qposadr[j];
    o.dadr = m->jnt_dofadr[j];
    o.geom0 = m->body_geomadr[b];
    o.ngeom = m->body_geomnum[b];
    body_obj_[std::size_t(b)] = int(objs_.size());
    objs_.push_back(o);
  }
  // Bodies that move on their own: anything not welded to the world (it has dofs in its chain) or mocap, with
  // geoms, that is not a sleepable object.
  for (int b = 1; b < m->nbody; ++b) {
    if (body_obj_[std::size_t(b)] >= 0 || m->body_geomnum[b] == 0) continue;
    if (m->body_weldid[b] == 0 && m->body_mocapid[b] < 0) continue;
    movers_.push_back(b);
    // The dofs that move it: its own and its ancestors' (a mocap body moves by itself: none listed, always moving).
    mover_dof0_.push_back(int(mover_dofs_.size()));
    if (m->body_mocapid[b] < 0)
      for (int a = b; a > 0; a = m->body_parentid[a])
        for (int k = 0; k < m->body_dofnum[a]; ++k) mover_dofs_.push_back(m->body_dofadr[a] + k);
    mover_ndof_.push_back(int(mover_dofs_.size()) - mover_dof0_.back());
  }
  contype_.assign(m->geom_contype, m->geom_contype + m->ngeom);
  conaffinity_.assign(m->geom_conaffinity, m->geom_conaffinity + m->ngeom);
}

bool SleepManager::near(const mjModel* m, const mjData* d, const Obj& o, int other) const noexcept {
  const int g1 = m->body_geomadr[other], n1 = m->body_geomnum[other];
  for (int a = o.geom0; a < o.geom0 + o.ngeom; ++a)
    for (int b = g1; b < g1 + n1; ++b) {
      const double* pa = d->geom_xpos + 3 * a;
      const double* pb = d->geom_xpos + 3 * b;
      const double dx = pa[0] - pb[0], dy = pa[1] - pb[1], dz = pa[2] - pb[2];
      const double r = m->geom_rbound[a] + m->geom_rbound[b] + opt_.margin_m;
      if (m->geom_rbound[b] == 0 || m->geom_rbound[a] == 0) return true;  // rbound 0: a plane
      if (dx * dx + dy * dy + dz * dz >= r * r) continue;
      // Both bounding spheres and both hull capsules within the margin (each contains its geom): long links and
      // the box's thin walls are near only where they are.
      Vec3 a0, a1, b0, b1;
      double ra, rb;
      hull(m, d, a, a0, a1, ra);
      hull(m, d, b, b0, b1, rb);
      if (capsule_distance(a0, a1, ra, b0, b1, rb) < opt_.margin_m) return true;
    }
  return false;
}

void SleepManager::sleep(const mjModel* m, mjData* d, Obj& o) noexcept {
  o.asleep = true;
  for (int i = 0; i < 7; ++i) o.pose[i] = d->qpos[o.qadr + i];
  for (int i = 0; i < 6; ++i) d->qvel[o.dadr + i] = 0.0;
  for (int g = o.geom0; g < o.geom0 + o.ngeom; ++g) m->geom_contype[g] = m->geom_conaffinity[g] = 0;
  const double mass = m->body_subtreemass[o.body];
  for (int i = 0; i < 3; ++i) d->xfrc_applied[6 * o.body + i] = -mass * m->opt.gravity[i];
}

void SleepManager::wake(const mjModel* m, mjData* d, Obj& o) noexcept {
  o.asleep = false;
  o.rest = 0.0;
  for (int g = o.geom0; g < o.geom0 + o.ngeom; ++g) {
    m->geom_contype[g] = contype_[std::size_t(g)];
    m->geom_conaffinity[g] = conaffinity_[std::size_t(g)];
  }
  for (int i = 0; i < 3; ++i) d->xfrc_applied[6 * o.body + i] = 0.0;
}

bool SleepManager::moving(const mjModel* m, const mjData* d, std::size_t i) const noexcept {
  if (m->body_mocapid[movers_[i]] >= 0) return true;
  const int* dof = mover_dofs_.data() + mover_dof0_[i];
  for (int k = 0; k < mover_ndof_[i]; ++k)
    if (d->qvel[dof[k]] != 0.0) return true;
  return false;
}

void SleepManager::update(const mjModel* cm, mjData* d) noexcept {
  if (!opt_.enabled || objs_.empty()) return;
  // Sleeping toggles geom_contype in the model: the model is this world's own (World owns it), so this is a
  // run-time state of the simulation, not a change of the scenario's description.
  mjModel* m = const_cast<mjModel*>(cm);
  const double dt = m->opt.timestep;
  // 1. Wake: moved by someone, or near an awake moving body; spread to sleeping neighbours until nothing changes.
  for (Obj& o : objs_) {
    if (!o.asleep) continue;
    bool moved = false;
    for (int i = 0; i < 7; ++i) moved |= std::abs(d->qpos[o.qadr + i] - o.pose[i]) > 1e-9;  // not rounding
    bool wake_now = moved;
    for (std::size_t i = 0; i < movers_.size() && !wake_now; ++i)
      wake_now = moving(m, d, i) && near(m, d, o, movers_[i]);
    if (wake_now) wake(m, d, o);
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (Obj& o : objs_) {
      if (!o.asleep) continue;
      for (const Obj& p : objs_)
        if (!p.asleep && near(m, d, o, p.body)) {
          wake(m, d, o);
          changed = true;
          break;
        }
    }
  }
  // 2. Rest timers and candidates. At rest = the pose stays within a small box around where the rest began
  //    (instantaneous speed is no test: stiff resting contacts chatter at up to a few cm/s for single steps).
  for (Obj& o : objs_) {
    if (o.asleep) continue;
    const double* q = d->qpos + o.qadr;
    const double dp = std::hypot(q[0] - o.ref[0], q[1] - o.ref[1], q[2] - o.ref[2]);
    const double dot = std::abs(q[3] * o.ref[3] + q[4] * o.ref[4] + q[5] * o.ref[5] + q[6] * o.ref[6]);
    const double dangle = 2.0 * std::acos(std::min(1.0, dot));
    if (o.rest == 0.0 || dp > opt_.position_tolerance_m || dangle > opt_.angle_tolerance_rad) {
      for (int i = 0; i < 7; ++i) o.ref[i] = q[i];
      o.rest = dt;
    } else {
      o.rest += dt;
    }
    o.candidate = o.rest >= opt_.rest_time_s;
  }
  // 3. A candidate near a mover or a non-candidate awake object stays awake, and so does every candidate near it.
  for (Obj& o : objs_) {
    if (!o.candidate) continue;
    for (std::size_t i = 0; i < movers_.size(); ++i)
      if (moving(m, d, i) && near(m, d, o, movers_[i])) {
        o.candidate = false;
        break;
      }
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (Obj& o : objs_) {
      if (!o.candidate) continue;
      for (const Obj& p : objs_)
        if (&p != &o && !p.asleep && !p.candidate && near(m, d, o, p.body)) {
          o.candidate = false;
          changed = true;
          break;
        }
    }
  }
  for (Obj& o : objs_)
    if (o.candidate) sleep(m, d, o), o.candidate = false;
  // 4. Sleeping objects hold their pose exactly.
  for (Obj& o : objs_) {
    if (!o.asleep) continue;
    for (int i = 0; i < 7; ++i) d->qpos[o.qadr + i] = o.pose[i];
    for (int i = 0; i < 6; ++i) d->qvel[o.dadr + i] = 0.0;
  }
}

void SleepManager::wake_all(const mjModel* cm, mjData* d) noexcept {
  mjModel* m = const_cast<mjModel*>(cm);
  for (Obj& o : objs_)
    if (o.asleep) wake(m, d, o);
}

bool SleepManager::asleep(int body) const noexcept {
  if (body < 0 || std::size_t(body) >= body_obj_.size() || body_obj_[std::size_t(body)] < 0) return false;
  return objs_[std::size_t(body_obj_[std::size_t(body)])].asleep;
}

int SleepManager::sleeping_count() const noexcept {
  int n = 0;
  for (const Obj& o : objs_) n += o.asleep;
  return n;
}

}  // namespace cellmate::sim
