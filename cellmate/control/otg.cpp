// cellmate/control/otg.cpp — see otg.hpp for the contract and docs/otg.md for the derivation.
#include "cellmate/control/otg.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cellmate::control {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Segments {
  int n = 0;
  double t[OtgProfile::kMaxSegments];
  double j[OtgProfile::kMaxSegments];
  void add(double dt, double jerk) noexcept {
    if (dt > 0.0 && n < OtgProfile::kMaxSegments) t[n] = dt, j[n] = jerk, ++n;
  }
};

inline void integrate(double t, double j, double& p, double& v, double& a) noexcept {
  p += t * (v + t * (0.5 * a + t * j / 6.0));
  v += t * (a + 0.5 * t * j);
  a += t * j;
}

/// The time-optimal jerk-limited velocity change (v0, a0) → (v1, 0), |a0| ≤ A: acceleration ramped to a peak
/// (held at ±A if reached), ramped back to 0. Direction: up if v1 ≥ v_stop = v0 + a0|a0|/(2J).
struct VelChange {
  double t[3];
  double j[3];
  double duration() const noexcept { return t[0] + t[1] + t[2]; }
};

inline VelChange vel_change(double v0, double a0, double v1, double A, double J) noexcept {
  const double vstop = v0 + a0 * std::abs(a0) / (2.0 * J);
  const double s = v1 >= vstop ? 1.0 : -1.0;
  const double as = s * a0, dv = s * (v1 - v0);
  double ap = std::sqrt(std::max(0.0, J * dv + 0.5 * as * as));
  double hold = 0.0;
  if (ap > A) {
    ap = A;
    hold = std::max(0.0, (dv - (2.0 * A * A - as * as) / (2.0 * J)) / A);
  }
  VelChange c;
  c.t[0] = std::max(0.0, (ap - as) / J), c.t[1] = hold, c.t[2] = ap / J;
  c.j[0] = s * J, c.j[1] = 0.0, c.j[2] = -s * J;
  return c;
}

/// One joint's problem after the brake: state (pb, vb, ab) at time tb, target (pf, vf, 0), limits V, A, J.
struct Dof {
  double V, A, J;
  double pb, vb, ab;
  double pf, vf;
  double delta;  // pf − pb
  Segments brake;
  double brake_t = 0.0;
  double p0, v0, a0;

  // Sample points of the peak velocity: the breakpoints of D(v_p) (where a velocity change switches direction,
  // v_p = v_stop and v_p = v_f, or starts to reach ±a_max) with 0 and ±V, and kPerPiece Chebyshev points inside
  // each piece between them (clustered at the ends, where D has square-root behaviour).
  static constexpr int kBreaks = 9;
  static constexpr int kPerPiece = 2;
  static constexpr int G = kBreaks + (kBreaks - 1) * (kPerPiece + 1);  // + one vertex per piece
  int ng = 0;
  int k0 = 0;  // index of v_p = 0
  double vp[G];
  double f[G];
  double tab[G];

  struct Eval {
    double f;    // Δp − D(v_p)
    double tab;  // duration of the two velocity changes
  };

  Eval eval(double v) const noexcept {
    const VelChange c1 = vel_change(vb, ab, v, A, J);
    const VelChange c2 = vel_change(v, 0.0, vf, A, J);
    double p = 0.0, vv = vb, a = ab;
    for (int i = 0; i < 3; ++i) integrate(c1.t[i], c1.j[i], p, vv, a);
    vv = v, a = 0.0;
    for (int i = 0; i < 3; ++i) integrate(c2.t[i], c2.j[i], p, vv, a);
    return {delta - p, c1.duration() + c2.duration()};
  }

  /// Duration with a cruise at v (t_c = f / v ≥ 0), +inf where infeasible.
  static double duration_of(double v, const Eval& e) noexcept {
    if (v == 0.0) return e.f == 0.0 ? e.tab : kInf;
    const double tc = e.f / v;
    return tc >= 0.0 ? e.tab + tc : kInf;
  }

  void setup(double p0_, double v0_, double a0_, double pf_, double vf_, double V_, double A_, double J_) noexcept {
    p0 = p0_, v0 = v0_, a0 = a0_, pf = pf_, vf = vf_, V = V_, A = A_, J = J_;
    double p = p0, v = v0, a = a0;
    brake.n = 0;
    // |a| > A: back to ±A at ∓J.
    if (std::abs(a) > A) {
      const double s = a > 0 ? 1.0 : -1.0;
      const double t = (std::abs(a) - A) / J;
      brake.add(t, -s * J);
      integrate(t, -s * J, p, v, a);
      a = s * A;
    }
    // v_stop beyond ±V: jerk ∓J (and a hold at ∓A) until v_stop = ±V.
    const double vstop = v + a * std::abs(a) / (2.0 * J);
    if (std::abs(vstop) > V * (1.0 + 1e-12)) {
      const double s = vstop > 0 ? 1.0 : -1.0;
      const double as = s * a;  // in the frame where the excess is positive
      // v1: the velocity at the instant a = 0 of the −J ramp through the current state (ahead of it for as ≥ 0,
      // where v1 = v_stop; behind it for as < 0, where the ramp has lost J τ0²/2 since): both v + as²/(2J).
      const double v1 = s * v + 0.5 * as * as / J;
      const double tau0 = -as / J;  // time since that instant (negative: still ahead)
      double tau = std::sqrt(std::max(0.0, (v1 - V) / J));
      double hold = 0.0;
      if (J * tau > A) {
        tau = A / J;
        hold = std::max(0.0, (v1 - A * A / J - V) / A);
      }
      const double ramp = std::max(0.0, tau - tau0);
      brake.add(ramp, -s * J);
      integrate(ramp, -s * J, p, v, a);
      brake.add(hold, 0.0);
      integrate(hold, 0.0, p, v, a);
    }
    brake_t = 0.0;
    for (int i = 0; i < brake.n; ++i) brake_t += brake.t[i];
    pb = p, vb = v, ab = std::clamp(a, -A, A);
    delta = pf - pb;
  }

  void scan() noexcept {
    const double vstop = vb + ab * std::abs(ab) / (2.0 * J);
    const double reach_a = (A * A - 0.5 * ab * ab) / J;  // change A reaches ±a_max beyond v_b ± this
    double br[kBreaks] = {-V, 0.0, V, vstop, vf, vf - A * A / J, vf + A * A / J, vb + reach_a, vb - reach_a};
    int nb = 0;
    for (double x : br) {  // clamp, insertion sort, unique (0 kept exactly)
      if (!(x >= -V && x <= V)) continue;
      if (std::abs(x) <= 1e-15 * V) x = 0.0;
      int i = nb++;
      while (i > 0 && br[i - 1] > x) br[i] = br[i - 1], --i;
      br[i] = x;
    }
    int u = 0;
    for (int i = 0; i < nb; ++i)
      if (u == 0 || br[i] > br[u - 1] + 1e-15 * V) br[u++] = br[i];
    ng = 0;
    auto add = [this](double x) {
      const Eval e = eval(x);
      vp[ng] = x, f[ng] = e.f, tab[ng] = e.tab, ++ng;
    };
    add(br[0]);
    if (br[0] == 0.0) k0 = 0;
    for (int i = 0; i + 1 < u; ++i) {
      const int first = ng - 1;  // the piece's left end
      for (int c = 1; c <= kPerPiece; ++c) {
        const double w = 0.5 * (1.0 - std::cos(3.14159265358979323846 * c / (kPerPiece + 1)));
        const double x = br[i] + w * (br[i + 1] - br[i]);
        if (x > vp[ng - 1] && x < br[i + 1]) add(x);
      }
      add(br[i + 1]);
      if (br[i + 1] == 0.0) k0 = ng - 1;
      // Inside a piece D is one closed-form expression — a quadratic in v_p where both changes hold ±a_max — so
      // f may turn and cross zero twice between two samples. Sample its turning point too: the vertex of the
      // parabola through the three samples around the least |f| (exact for a quadratic piece).
      const int last = ng - 1;
      if (last - first < 2) continue;
      int im = first;
      for (int k = first; k <= last; ++k)
        if (std::abs(f[k]) < std::abs(f[im])) im = k;
      const int c = std::clamp(im, first + 1, last - 1);
      const double x0 = vp[c - 1], x1 = vp[c], x2 = vp[c + 1];
      const double d1 = (f[c] - f[c - 1]) / (x1 - x0), d2 = (f[c + 1] - f[c]) / (x2 - x1);
      const double cc = (d2 - d1) / (x2 - x0);
      if (cc == 0.0) continue;
      const double xv = 0.5 * (x0 + x1) - d1 / (2.0 * cc);
      if (!(xv > vp[first] && xv < vp[last])) continue;
      int pos = first + 1;  // insert xv in order
      while (pos <= last && vp[pos] < xv) ++pos;
      if (xv == vp[pos - 1] || (pos <= last && xv == vp[pos])) continue;
      const Eval e = eval(xv);
      for (int k = ng; k > pos; --k) vp[k] = vp[k - 1], f[k] = f[k - 1], tab[k] = tab[k - 1];
      vp[pos] = xv, f[pos] = e.f, tab[pos] = e.tab, ++ng;
      if (k0 >= pos && vp[k0 + 1] == 0.0) ++k0;
    }
  }

  /// Illinois (modified regula falsi) on g over [lo, hi] with g(lo) glo, g(hi) ghi of opposite signs (or zero).
  template <class Fn>
  static double solve(Fn g, double lo, double glo, double hi, double ghi, double tol) noexcept {
    if (glo == 0.0) return lo;
    if (ghi == 0.0) return hi;
    int side = 0;
    for (int it = 0; it < 200; ++it) {
      double x = (lo * ghi - hi * glo) / (ghi - glo);
      if (!(x > std::min(lo, hi) && x < std::max(lo, hi))) x = 0.5 * (lo + hi);
      if (it % 8 == 7) x = 0.5 * (lo + hi);  // guaranteed shrink
      if (x == lo || x == hi) break;
      const double gx = g(x);
      if (gx == 0.0) return x;
      if ((gx > 0) == (ghi > 0)) {
        hi = x, ghi = gx;
        if (side == 1) glo *= 0.5;
        side = 1;
      } else {
        lo = x, glo = gx;
        if (side == -1) ghi *= 0.5;
        side = -1;
      }
      if (std::abs(hi - lo) <=
          tol + 4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(lo), std::abs(hi)))
        break;
    }
    return std::abs(glo) < std::abs(ghi) ? lo : hi;
  }

  double root_f(int i) const noexcept {
    return solve([this](double v) { return eval(v).f; }, vp[i], f[i], vp[i + 1], f[i + 1], 1e-16 * V);
  }

  bool zero_at_rest() const noexcept { return std::abs(f[k0]) <= 1e-14 * (1.0 + std::abs(pf) + std::abs(pb)); }

  /// Writes the profile for peak velocity v with cruise tc.
  void build(double v, double tc, OtgProfile& out) const noexcept {
    Segments s = brake;
    const VelChange c1 = vel_change(vb, ab, v, A, J);
    const VelChange c2 = vel_change(v, 0.0, vf, A, J);
    for (int i = 0; i < 3; ++i) s.add(c1.t[i], c1.j[i]);
    s.add(tc, 0.0);
    for (int i = 0; i < 3; ++i) s.add(c2.t[i], c2.j[i]);
    out.n = s.n;
    out.duration = 0.0;
    for (int i = 0; i < OtgProfile::kMaxSegments; ++i) {
      out.t[i] = i < s.n ? s.t[i] : 0.0;
      out.j[i] = i < s.n ? s.j[i] : 0.0;
      out.duration += out.t[i];
    }
    out.p0 = p0, out.v0 = v0, out.a0 = a0, out.pf = pf, out.vf = vf;
    out.brake_duration = brake_t;
    out.peak_velocity = v;
    out.cruise_duration = tc;
    out.velocity_limit_reached = tc > 0.0 && std::abs(v) >= V * (1.0 - 1e-12);
  }

  // The grid merged with the roots of f between grid points (where t_c = 0), in increasing v_p: the peak
  // velocity xs, the duration ds (+inf where t_c < 0) and the two changes' duration ts of each point.
  double xs[2 * G];
  double ds[2 * G];
  double ts[2 * G];
  int m = 0;

  /// Brake, scan, roots: done once per joint and input.
  void prepare(double p0_, double v0_, double a0_, double pf_, double vf_, double V_, double A_, double J_) noexcept {
    setup(p0_, v0_, a0_, pf_, vf_, V_, A_, J_);
    scan();
    m = 0;
    for (int i = 0; i < ng; ++i) {
      xs[m] = vp[i], ds[m] = duration_of(vp[i], {f[i], tab[i]}), ts[m] = tab[i], ++m;
      if (i + 1 < ng && (f[i] <= 0.0) != (f[i + 1] <= 0.0)) {
        const double r = root_f(i);
        const Eval e = eval(r);
        xs[m] = r, ts[m] = e.tab, ds[m] = e.tab + (r != 0.0 ? std::max(0.0, e.f / r) : 0.0), ++m;
      }
    }
  }

  bool min_time(OtgProfile& out) const noexcept {
    double best_t = kInf, best_v = 0.0, best_tc = 0.0;
    if (zero_at_rest()) best_t = tab[k0];
    for (int i = 0; i < m; ++i)
      if (ds[i] < best_t) best_t = ds[i], best_v = xs[i], best_tc = ds[i] - ts[i];
    if (!(best_t < kInf)) return false;
    build(best_v, best_tc, out);
    return true;
  }

  bool with_duration(double T, OtgProfile& out, double& next) const noexcept {
    next = kInf;
    T -= brake_t;
    if (zero_at_rest() && tab[k0] <= T) {  // stand still at v_p = 0 for the rest
      build(0.0, T - tab[k0], out);
      return true;
    }
    auto g = [this, T](double v) {
      const Eval e = eval(v);
      return duration_of(v, e) - T;
    };
    for (int i = 0; i < m; ++i) {
      if (std::abs(ds[i] - T) <= 1e-13 * (1.0 + T)) {  // a sample of exactly this duration (e.g. a raised T)
        build(xs[i], std::max(0.0, T - ts[i]), out);
        return true;
      }
      if (ds[i] < kInf && ds[i] > T) next = std::min(next, ds[i] + brake_t);
    }
    for (int i = 0; i + 1 < m; ++i) {
      const double d0 = ds[i], d1 = ds[i + 1];
      const bool f0 = d0 < kInf, f1 = d1 < kInf;
      double lo = 0, hi = 0, glo = 0, ghi = 0;
      bool found = false;
      if (f0 && f1 && ((d0 - T <= 0.0) != (d1 - T <= 0.0))) {
        lo = xs[i], hi = xs[i + 1], glo = d0 - T, ghi = d1 - T, found = true;
      }
      if (!found) continue;
      const double v = solve(g, lo, glo, hi, ghi, 1e-16 * V);
      const Eval e = eval(v);
      const double tc = T - e.tab;
      if (v == 0.0 || !(tc >= 0.0)) continue;
      if (std::abs(e.f / v - tc) > 1e-9 * (1.0 + T)) continue;  // not a solution after all
      build(v, tc, out);
      return true;
    }
    return near_zero(T, out);
  }

  /// The branch at v_p → 0 on the side sgn = sign f(0), where t_c = f/v_p > 0 and the duration grows without
  /// bound: from the estimate T ≈ T_AB(0) + f(0)/v_p, bracket T(v_p) = T (g ≤ 0 further out, g > 0 nearer 0)
  /// with no infeasible point between, then Illinois. T here excludes the brake.
  bool near_zero(double T, OtgProfile& out) const noexcept {
    const double f0 = f[k0], excess = T - tab[k0];
    if (zero_at_rest() || !(excess > 0.0)) return false;
    const double sgn = f0 > 0.0 ? 1.0 : -1.0;
    auto g = [this, T](double v) { return duration_of(v, eval(v)) - T; };
    auto fv = [this](double v) { return eval(v).f; };
    auto boundary = [&](double a, double b) {  // the root of f between a feasible a and an infeasible b
      return solve(fv, a, fv(a), b, fv(b), 1e-16 * V);
    };
    double y = sgn * std::min(V, std::abs(f0) / excess);
    double gy = g(y);
    double lo = 0, glo = 0, hi = 0, ghi = 0;
    bool found = false;
    if (gy < kInf && gy > 0.0) {  // outward until g ≤ 0
      hi = y, ghi = gy;
      for (int it = 0; it < 64 && !found; ++it) {
        const double z = std::abs(2.0 * hi) >= V ? sgn * V : 2.0 * hi;
        const double gz = g(z);
        if (!(gz < kInf)) {
          const double r = boundary(hi, z);
          const double gr = g(r) < kInf ? g(r) : eval(r).tab - T;
          if (gr <= 0.0) lo = r, glo = gr, found = true;
          break;
        }
        if (gz <= 0.0) {
          lo = z, glo = gz, found = true;
        } else {
          hi = z, ghi = gz;
          if (z == sgn * V) break;
        }
      }
    } else {  // inward (halving) until g > 0, restarting the g ≤ 0 end after an infeasible stretch
      bool have_lo = gy < kInf;
      double prev = y;
      if (have_lo) lo = y, glo = gy;
      for (int it = 0; it < 1100 && !found; ++it) {
        const double z = 0.5 * prev;
        if (z == 0.0) break;
        const double gz = g(z);
        if (!(gz < kInf)) {
          have_lo = false;
        } else if (gz <= 0.0) {
          lo = z, glo = gz, have_lo = true;
        } else {
          if (!have_lo) {  // entered the feasible set from an infeasible stretch: its boundary is the g ≤ 0 end
            const double r = boundary(z, prev);
            const double gr = eval(r).tab - T;
            if (!(gr <= 0.0)) break;
            lo = r, glo = gr;
          }
          hi = z, ghi = gz, found = true;
        }
        prev = z;
      }
    }
    if (!found) return false;
    const double v = solve(g, lo, glo, hi, ghi, 1e-16 * V);
    const Eval e = eval(v);
    const double tc = T - e.tab;
    if (v == 0.0 || !(tc >= 0.0) || std::abs(e.f / v - tc) > 1e-9 * (1.0 + T)) return false;
    build(v, tc, out);
    return true;
  }
};

bool finite(const JointVector& x) noexcept { return x.allFinite(); }

}  // namespace

const char* to_string(OtgResult r) noexcept {
  switch (r) {
    case OtgResult::kWorking:
      return "working";
    case OtgResult::kFinished:
      return "finished";
    case OtgResult::kError:
      return "error";
  }
  return "?";
}

const char* to_string(OtgError e) noexcept {
  switch (e) {
    case OtgError::kNone:
      return "none";
    case OtgError::kDofMismatch:
      return "an input vector is not of the generator's number of joints";
    case OtgError::kNonFinite:
      return "NaN or Inf in the current state, the target or a limit";
    case OtgError::kBadLimit:
      return "a velocity, acceleration or jerk limit is not positive";
    case OtgError::kTargetVelocity:
      return "the target velocity exceeds the velocity limit";
    case OtgError::kCalculationFailed:
      return "no profile found";
  }
  return "?";
}

OtgInput OtgInput::make(int dof, double v_max, double a_max, double j_max) {
  OtgInput in;
  in.current_position = JointVector::Zero(dof);
  in.current_velocity = JointVector::Zero(dof);
  in.current_acceleration = JointVector::Zero(dof);
  in.target_position = JointVector::Zero(dof);
  in.target_velocity = JointVector::Zero(dof);
  in.max_velocity = JointVector::Constant(dof, v_max);
  in.max_acceleration = JointVector::Constant(dof, a_max);
  in.max_jerk = JointVector::Constant(dof, j_max);
  return in;
}

void OtgProfile::at_time(double time, double& p, double& v, double& a) const noexcept {
  if (time >= duration) {
    p = pf + vf * (time - duration), v = vf, a = 0.0;
    return;
  }
  p = p0, v = v0, a = a0;
  double left = std::max(0.0, time);
  for (int i = 0; i < n; ++i) {
    const double dt = std::min(left, t[i]);
    integrate(dt, j[i], p, v, a);
    left -= dt;
    if (left <= 0.0) break;
  }
}

void OtgProfile::integrated_end(double& p, double& v, double& a) const noexcept {
  p = p0, v = v0, a = a0;
  for (int i = 0; i < n; ++i) integrate(t[i], j[i], p, v, a);
}

void OtgTrajectory::at_time(double t, JointVector& p, JointVector& v, JointVector& a) const noexcept {
  p.resize(dof), v.resize(dof), a.resize(dof);
  for (int i = 0; i < dof; ++i) profiles[size_t(i)].at_time(t, p[i], v[i], a[i]);
}

void OtgOutput::pass_to_input(OtgInput& in) const noexcept {
  in.current_position = new_position;
  in.current_velocity = new_velocity;
  in.current_acceleration = new_acceleration;
}

OtgError validate_input(const OtgInput& in, int dof) noexcept {
  const JointVector* vs[] = {&in.current_position, &in.current_velocity, &in.current_acceleration, &in.target_position,
                             &in.target_velocity,  &in.max_velocity,     &in.max_acceleration,     &in.max_jerk};
  for (const JointVector* x : vs)
    if (x->size() != dof) return OtgError::kDofMismatch;
  for (const JointVector* x : vs)
    if (!finite(*x)) return OtgError::kNonFinite;
  for (int i = 0; i < dof; ++i) {
    if (!(in.max_velocity[i] > 0.0) || !(in.max_acceleration[i] > 0.0) || !(in.max_jerk[i] > 0.0))
      return OtgError::kBadLimit;
    if (std::abs(in.target_velocity[i]) > in.max_velocity[i]) return OtgError::kTargetVelocity;
  }
  return OtgError::kNone;
}

bool otg_min_time_profile(double p0, double v0, double a0, double pf, double vf, double v_max, double a_max,
                          double j_max, OtgProfile& out) noexcept {
  Dof d;
  d.prepare(p0, v0, a0, pf, vf, v_max, a_max, j_max);
  return d.min_time(out);
}

bool otg_profile_with_duration(double p0, double v0, double a0, double pf, double vf, double v_max, double a_max,
                               double j_max, double duration, OtgProfile& out, double& next_duration) noexcept {
  Dof d;
  d.prepare(p0, v0, a0, pf, vf, v_max, a_max, j_max);
  return d.with_duration(duration, out, next_duration);
}

Otg::Otg(int dof, double dt) : dof_(std::clamp(dof, 1, kMaxDof)), dt_(dt > 0.0 ? dt : 1e-3) {
  last_input_ = OtgInput::make(dof_, 1.0, 1.0, 1.0);
  last_p_ = last_v_ = last_a_ = JointVector::Zero(dof_);
}

void Otg::reset() noexcept {
  have_trajectory_ = stopping_ = have_last_state_ = false;
  time_ = 0.0;
}

OtgError Otg::calculate(const OtgInput& in, OtgTrajectory& traj) const noexcept {
  const OtgError err = validate_input(in, dof_);
  if (err != OtgError::kNone) return err;
  traj.dof = dof_;
  double T = 0.0;
  Dof dofs[kMaxDof];  // 2.7 kB each: with `synced` below, ~35 kB of stack for kMaxDof = 12
  for (int i = 0; i < dof_; ++i) {
    OtgProfile& pr = traj.profiles[size_t(i)];
    dofs[i].prepare(in.current_position[i], in.current_velocity[i], in.current_acceleration[i], in.target_position[i],
                    in.target_velocity[i], in.max_velocity[i], in.max_acceleration[i], in.max_jerk[i]);
    if (!dofs[i].min_time(pr)) return OtgError::kCalculationFailed;
    T = std::max(T, pr.duration);
  }
  traj.duration = T;
  traj.synchronized = dof_ == 1;
  if (in.synchronization == OtgSynchronization::kNone || dof_ == 1) return OtgError::kNone;
  // Time synchronisation: every joint at the slowest's duration, raised past blocked intervals.
  std::array<OtgProfile, kMaxDof> synced;
  for (int round = 0; round < 2 * dof_ + 2; ++round) {
    bool all = true;
    double raise = 0.0;
    for (int i = 0; i < dof_; ++i) {
      const OtgProfile& pr = traj.profiles[size_t(i)];
      if (std::abs(pr.duration - T) <= 1e-12 * (1.0 + T)) {
        synced[size_t(i)] = pr;
        continue;
      }
      double next = kInf;
      if (!dofs[i].with_duration(T, synced[size_t(i)], next)) {
        // T lies in a gap of this joint's durations: every joint must take at least its next one.
        all = false;
        raise = std::max(raise, next);
      }
    }
    if (all) {
      for (int i = 0; i < dof_; ++i) traj.profiles[size_t(i)] = synced[size_t(i)];
      traj.duration = T;
      traj.synchronized = true;
      return OtgError::kNone;
    }
    if (!(raise < kInf)) break;
    T = raise;
  }
  return OtgError::kNone;  // unsynchronised: each joint time-optimal
}

OtgResult Otg::update(const OtgInput& in, OtgOutput& out) noexcept {
  out.new_calculation = false;
  const OtgError err = validate_input(in, dof_);
  if (err != OtgError::kNone) {
    out.error = err;
    if (!stopping_) {
      stopping_ = true;
      if (have_trajectory_ && have_last_state_) {
        // A jerk-limited stop from the last output state with the last valid limits: velocity to 0.
        for (int i = 0; i < dof_; ++i) {
          Dof d;
          d.setup(last_p_[i], last_v_[i], last_a_[i], 0.0, 0.0, last_input_.max_velocity[i],
                  last_input_.max_acceleration[i], last_input_.max_jerk[i]);
          OtgProfile& pr = traj_.profiles[size_t(i)];
          d.build(0.0, 0.0, pr);
          double p, v, a;
          pr.integrated_end(p, v, a);
          pr.pf = p, pr.vf = 0.0;
        }
        traj_.duration = 0.0;
        for (int i = 0; i < dof_; ++i) traj_.duration = std::max(traj_.duration, traj_.profiles[size_t(i)].duration);
        traj_.synchronized = false;
        time_ = 0.0;
      } else {
        // Never a valid trajectory: hold the current position (or the last output one) at rest.
        for (int i = 0; i < dof_; ++i) {
          const bool ok = in.current_position.size() == dof_ && std::isfinite(in.current_position[i]);
          const double p = ok ? in.current_position[i] : last_p_[i];
          OtgProfile& pr = traj_.profiles[size_t(i)];
          pr = OtgProfile{};
          pr.p0 = pr.pf = p;
        }
        traj_.dof = dof_;
        traj_.duration = 0.0;
        traj_.synchronized = false;
        time_ = 0.0;
      }
      traj_.dof = dof_;
      have_trajectory_ = false;
    }
    time_ += dt_;
    traj_.at_time(time_, out.new_position, out.new_velocity, out.new_acceleration);
    out.time = time_, out.duration = traj_.duration, out.synchronized = false;
    out.trajectory = traj_;
    last_p_ = out.new_position, last_v_ = out.new_velocity, last_a_ = out.new_acceleration;
    have_last_state_ = true;
    return OtgResult::kError;
  }
  if (!have_trajectory_ || !(in == last_input_)) {
    const OtgError e = calculate(in, traj_);
    if (e != OtgError::kNone) {
      // Not reachable for a validated input; hold where the input is.
      out.error = e;
      out.new_position = in.current_position;
      out.new_velocity.setZero(dof_);
      out.new_acceleration.setZero(dof_);
      return OtgResult::kError;
    }
    last_input_ = in;
    have_trajectory_ = true;
    stopping_ = false;
    time_ = 0.0;
    out.new_calculation = true;
  }
  out.error = OtgError::kNone;
  time_ += dt_;
  traj_.at_time(time_, out.new_position, out.new_velocity, out.new_acceleration);
  out.time = time_;
  out.duration = traj_.duration;
  out.synchronized = traj_.synchronized;
  out.trajectory = traj_;
  // As Ruckig: the state handed out becomes the expected current state, so that an input fed back from this
  // output is not a new input.
  last_input_.current_position = out.new_position;
  last_input_.current_velocity = out.new_velocity;
  last_input_.current_acceleration = out.new_acceleration;
  last_p_ = out.new_position, last_v_ = out.new_velocity, last_a_ = out.new_acceleration;
  have_last_state_ = true;
  return time_ >= traj_.duration ? OtgResult::kFinished : OtgResult::kWorking;
}

}  // namespace cellmate::control
