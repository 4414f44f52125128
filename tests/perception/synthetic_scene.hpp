// tests/perception/synthetic_scene.hpp — an analytic depth renderer for perception tests and benchmarks: a table
// plane, oriented boxes (box walls, floor, a forearm) and vertical cylinders (items), seen by a PinholeCamera
// with the simulator's pixel convention (cellmate/sim/camera.hpp). Exact ray intersections, optional gaussian
// depth noise, random dropouts (0) and NaN pixels, so that tests know the truth to the micrometre.
#pragma once

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "cellmate/perception/depth.hpp"

namespace cellmate::perception::testing {

struct OrientedBox {
  Iso3 world_T_centre = Iso3::Identity();
  Vec3 half = Vec3::Zero();
};
struct VerticalCylinder {
  Vec3 bottom = Vec3::Zero();  ///< centre of the bottom disk
  double radius = 0, height = 0;
};

struct Scene {
  double table_z = 0.75;
  std::vector<OrientedBox> boxes;
  std::vector<VerticalCylinder> cylinders;
};

/// Open-top box of outer size l × w × h, wall thickness t, floor thickness f, bottom centre at world_T_box.
inline void add_open_box(Scene& s, const Iso3& world_T_box, double l, double w, double h, double t = 0.005,
                         double f = 0.005) {
  auto part = [&](const Vec3& c, const Vec3& half) {
    Iso3 p = world_T_box * Eigen::Translation3d(c);
    s.boxes.push_back({p, half});
  };
  part(Vec3(0, 0, f / 2), Vec3(l / 2, w / 2, f / 2));
  part(Vec3(l / 2 - t / 2, 0, h / 2), Vec3(t / 2, w / 2, h / 2));
  part(Vec3(-l / 2 + t / 2, 0, h / 2), Vec3(t / 2, w / 2, h / 2));
  part(Vec3(0, w / 2 - t / 2, h / 2), Vec3(l / 2 - t, t / 2, h / 2));
  part(Vec3(0, -w / 2 + t / 2, h / 2), Vec3(l / 2 - t, t / 2, h / 2));
}

/// Ray (origin o, direction d) against the scene: smallest t > 0, +inf for none.
inline double intersect(const Scene& s, const Vec3& o, const Vec3& d) {
  double best = std::numeric_limits<double>::infinity();
  if (std::abs(d.z()) > 1e-12) {
    const double t = (s.table_z - o.z()) / d.z();
    if (t > 0) best = t;
  }
  for (const OrientedBox& b : s.boxes) {  // slab method in the box frame
    const Iso3 inv = b.world_T_centre.inverse();
    const Vec3 lo = inv * o, ld = inv.linear() * d;
    double t0 = -std::numeric_limits<double>::infinity(), t1 = -t0;
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (std::abs(ld[a]) < 1e-15) {
        if (std::abs(lo[a]) > b.half[a]) miss = true;
        continue;
      }
      double ta = (-b.half[a] - lo[a]) / ld[a], tb = (b.half[a] - lo[a]) / ld[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
      if (t0 > t1) miss = true;
    }
    if (!miss && t0 > 0 && t0 < best) best = t0;
  }
  for (const VerticalCylinder& c : s.cylinders) {
    const double ztop = c.bottom.z() + c.height;
    if (std::abs(d.z()) > 1e-12) {  // top cap
      const double t = (ztop - o.z()) / d.z();
      const Vec3 p = o + t * d;
      if (t > 0 && t < best && (p.head<2>() - c.bottom.head<2>()).norm() <= c.radius) best = t;
    }
    const Vec2 oc = o.head<2>() - c.bottom.head<2>(), dd = d.head<2>();  // side
    const double a = dd.squaredNorm(), bq = 2 * oc.dot(dd), cq = oc.squaredNorm() - c.radius * c.radius;
    const double disc = bq * bq - 4 * a * cq;
    if (a > 1e-15 && disc >= 0) {
      const double t = (-bq - std::sqrt(disc)) / (2 * a);
      const double z = o.z() + t * d.z();
      if (t > 0 && t < best && z >= c.bottom.z() && z <= ztop) best = t;
    }
  }
  return best;
}

struct DepthNoise {
  double sigma_m = 0.0;
  double dropout = 0.0;       ///< fraction of pixels set to 0
  double nan_fraction = 0.0;  ///< fraction set to NaN (a faulty driver)
  unsigned seed = 1;
};

/// Depth along optical z per pixel (0 where nothing is hit).
inline std::vector<float> render_depth(const Scene& s, const PinholeCamera& cam, const DepthNoise& noise = {}) {
  std::vector<float> depth(std::size_t(cam.width) * std::size_t(cam.height), 0.0f);
  std::mt19937 rng(noise.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const Vec3 o = cam.world_T_camera.translation();
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const Vec3 dc((u + 0.5 - cam.cx) / cam.fx, (v + 0.5 - cam.cy) / cam.fy, 1.0);
      const double t = intersect(s, o, cam.world_T_camera.linear() * dc);  // direction has unit optical z
      float& px = depth[std::size_t(v) * std::size_t(cam.width) + std::size_t(u)];
      const double g = gauss(rng), r = uni(rng);
      if (!std::isfinite(t)) continue;
      px = float(t + noise.sigma_m * g);
      if (r < noise.dropout)
        px = 0.0f;
      else if (r < noise.dropout + noise.nan_fraction)
        px = std::numeric_limits<float>::quiet_NaN();
    }
  return depth;
}

/// Straight down from world point `eye`: image x along world +x, image y along world −y.
inline PinholeCamera down_camera(const Vec3& eye, int w = 640, int h = 480, double f = 570.0) {
  PinholeCamera c;
  c.width = w, c.height = h, c.fx = c.fy = f, c.cx = 0.5 * w, c.cy = 0.5 * h;
  c.world_T_camera = Iso3::Identity();
  c.world_T_camera.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  c.world_T_camera.translation() = eye;
  return c;
}

inline Iso3 planar_pose(double x, double y, double z, double yaw) {
  Iso3 t = Iso3::Identity();
  t.linear() = AngleAxis(yaw, Vec3::UnitZ()).toRotationMatrix();
  t.translation() = Vec3(x, y, z);
  return t;
}

}  // namespace cellmate::perception::testing
