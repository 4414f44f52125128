// cellmate/sim/camera.cpp — the culled ray caster (see camera.hpp for frames, units and why it exists).
// A frame is two passes: visibility() finds the nearest hit (ray parameter = depth, geom id) per pixel, visiting only
// the pixel rectangles of the geoms' bounding spheres; render() (shared with the rasterizer) then evaluates each hit
// surface once (normal, texel) for the grazing test and shading, and adds noise in a fixed order (depth, dropout, grey,
// thermal).
#include "cellmate/sim/camera.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cellmate::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite(double v) { return std::isfinite(v); }

Status invalid(std::string msg) { return make_error(ErrorCode::kInvalidArgument, std::move(msg)); }

// A frame's additive noise, one value per pixel (bias included), or null when there is none; rng is non-null
// whenever type != kNone (checked in render()). Drawn for every pixel in a fixed order, from the Rng's fast stream,
// normals by its float ziggurat in bulk (Rng::image_normals): per pixel, Box–Muller and then Boost's double
// ziggurat cost more than the render (docs/cameras.md#image-noise).
const float* frame_noise(const io::NoiseModel& n, Rng* rng, std::size_t count, std::vector<float>& buf) {
  if (n.type == io::NoiseType::kNone && n.bias == 0) return nullptr;
  buf.resize(count);
  switch (n.type) {
    case io::NoiseType::kGaussian:
      rng->image_normals(buf.data(), count, float(n.stddev));
      break;
    case io::NoiseType::kUniform:
      for (float& x : buf) x = float(n.half_width * (2.0 * rng->fast_uniform() - 1.0));
      break;
    case io::NoiseType::kNone:
      std::fill(buf.begin(), buf.end(), 0.0f);
      break;
  }
  if (n.bias != 0)
    for (float& x : buf) x += float(n.bias);
  return buf.data();
}

Status validate_noise(const io::NoiseModel& n, const char* what) {
  if (!finite(n.bias) || !finite(n.stddev) || !finite(n.half_width) || n.stddev < 0 || n.half_width < 0)
    return invalid(std::string("camera noise (") + what + "): stddev and half_width must be finite and >= 0");
  return {};
}

// The same filter as MuJoCo's mj_ray (body exclusion, alpha 0, geom group clamped to 0…mjNGROUP−1).
bool mj_filter(const mjModel* m, int g, std::uint32_t groups, int exclude_body) {
  if (m->geom_bodyid[g] == exclude_body) return false;
  const int mat = m->geom_matid[g];
  if (mat < 0 ? m->geom_rgba[4 * g + 3] == 0 : m->mat_rgba[4 * mat + 3] == 0) return false;
  const int group = std::clamp(m->geom_group[g], 0, mjNGROUP - 1);
  return (groups >> group) & 1u;
}

double ray_one(const mjModel* m, const mjData* d, int g, const mjtNum p[3], const mjtNum v[3]) {
  switch (m->geom_type[g]) {
    case mjGEOM_MESH:
      return mj_rayMesh(m, d, g, p, v);
    case mjGEOM_HFIELD:
      return mj_rayHfield(m, d, g, p, v);
    default:
      return mju_rayGeom(d->geom_xpos + 3 * g, d->geom_xmat + 9 * g, m->geom_size + 3 * g, p, v, m->geom_type[g]);
  }
}

// Pixel index range [lo, hi] whose ray slopes (i + 0.5 − c) / f can fall in [smin, smax], clamped to [0, n−1].
void slope_range(double smin, double smax, double f, double c, int n, int& lo, int& hi) {
  // ±1 pixel of margin: the rectangle only has to contain every ray that can hit, rounding included.
  const double a = std::floor(f * smin + c - 0.5) - 1.0;
  const double b = std::ceil(f * smax + c - 0.5) + 1.0;
  lo = a < 0.0 ? 0 : (a > n ? n : int(a));
  hi = b > n - 1 ? n - 1 : (b < -1.0 ? -1 : int(b));
}

// Slopes x/z of the two planes through the origin tangent to a circle at (x, z), radius r, with z > r.
void tangent_slopes(double x, double z, double r, double& smin, double& smax) {
  const double den = z * z - r * r;
  const double root = r * std::sqrt(std::max(0.0, x * x + den));
  smin = (x * z - root) / den;
  smax = (x * z + root) / den;
}

}  // namespace

Status validate(const CameraIntrinsics& k) {
  if (k.width <= 0 || k.height <= 0) return invalid("camera intrinsics: width and height must be > 0");
  if (k.width > 16384 || k.height > 16384) return invalid("camera intrinsics: width and height must be <= 16384");
  if (!finite(k.fx) || !finite(k.fy) || k.fx <= 0 || k.fy <= 0)
    return invalid("camera intrinsics: fx and fy must be finite and > 0");
  if (!finite(k.cx) || !finite(k.cy)) return invalid("camera intrinsics: cx and cy must be finite");
  if (!finite(k.near_m) || !finite(k.far_m) || k.near_m < 0 || k.far_m <= k.near_m)
    return invalid("camera intrinsics: need 0 <= near < far, finite");
  return {};
}

Result<CameraIntrinsics> intrinsics_from_spec(const io::CameraSpec& s) {
  CameraIntrinsics k{s.width, s.height, s.fx, s.fy, s.cx, s.cy, s.near, s.far};
  if (Status st = validate(k); !st) return st.error();
  return k;
}

Result<CameraIntrinsics> intrinsics_from_fov(int width, int height, double fov_y_rad, double near_m, double far_m) {
  if (!finite(fov_y_rad) || fov_y_rad <= 0 || fov_y_rad >= M_PI)
    return make_error(ErrorCode::kInvalidArgument, "camera intrinsics: fov_y must be in (0, pi)");
  const double f = 0.5 * height / std::tan(0.5 * fov_y_rad);
  CameraIntrinsics k{width, height, f, f, 0.5 * width, 0.5 * height, near_m, far_m};
  if (Status st = validate(k); !st) return st.error();
  return k;
}

CameraNoise camera_noise_from_spec(const io::SensorSpec& sensor) {
  CameraNoise n;
  switch (sensor.kind) {
    case io::SensorKind::kDepthCamera:
      n.depth = sensor.noise;
      break;
    case io::SensorKind::kIntensityCamera:
      n.grey = sensor.noise;
      break;
    case io::SensorKind::kThermalCamera:
      n.thermal = sensor.noise;
      break;
    default:
      break;
  }
  n.invalid_pixel_fraction = sensor.camera.invalid_pixel_fraction;
  return n;
}

Status CameraRenderer::init(const char* who, const mjModel* model, const SceneAppearance* appearance,
                            const CameraIntrinsics& intrinsics, const RenderOptions& options) {
  const std::string w = who;
  if (model == nullptr) return invalid(w + ": null model");
  if (Status st = validate(intrinsics); !st) return st;
  if (options.grey_supersample < 1 || options.grey_supersample > 8)
    return invalid(w + ": grey_supersample must be in [1, 8]");
  if (!finite(options.grazing_cos) || options.grazing_cos < 0 || options.grazing_cos >= 1)
    return invalid(w + ": grazing_cos must be in [0, 1)");
  if (!finite(options.background_grey) || !options.light.towards_light.allFinite() ||
      options.light.towards_light.norm() == 0 || !finite(options.light.ambient) || !finite(options.light.diffuse))
    return invalid(w + ": light and background must be finite, light dir != 0");
  if (appearance != nullptr) {
    if (appearance->geoms.size() != std::size_t(model->ngeom))
      return invalid(w + ": appearance has " + std::to_string(appearance->geoms.size()) + " geoms, the model " +
                     std::to_string(model->ngeom));
    for (const auto& tex : appearance->textures) {
      if (tex.width <= 0 || tex.height <= 0 || tex.pixels.size() != std::size_t(tex.width) * std::size_t(tex.height))
        return invalid(w + ": a texture's pixels do not match its size");
    }
    for (const auto& g : appearance->geoms) {
      if (g.texture >= int(appearance->textures.size()) || g.texture < -1)
        return invalid(w + ": a geom's texture index is out of range");
    }
  }
  m_ = model;
  app_ = appearance;
  k_ = intrinsics;
  opt_ = options;
  return {};
}

Result<RayCaster> RayCaster::create(const mjModel* model, const SceneAppearance* appearance,
                                    const CameraIntrinsics& intrinsics, const RenderOptions& options) {
  RayCaster c;
  if (Status st = c.init("RayCaster", model, appearance, intrinsics, options); !st) return st.error();
  c.cand_.reserve(std::size_t(model->ngeom));
  return c;
}

bool CameraRenderer::seen(int g) const {
  if (!mj_filter(m_, g, opt_.geom_groups, opt_.exclude_body)) return false;
  return app_ == nullptr || app_->geoms[std::size_t(g)].visible;
}

Mat3 CameraRenderer::world_R_geom(const mjData* d, int g) {
  const mjtNum* mat = d->geom_xmat + 9 * g;
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = mat[3 * i + j];
  return r;
}

double CameraRenderer::ray(const mjData* d, int g, const Vec3& dir) const {
  const mjtNum p[3] = {cam_p_.x(), cam_p_.y(), cam_p_.z()};
  const mjtNum v[3] = {dir.x(), dir.y(), dir.z()};
  return ray_one(m_, d, g, p, v);
}

void RayCaster::visibility(const mjData* d, const CameraIntrinsics& k, int grid, bool depth_only, Hits& h) {
  const mjModel* m = m_;
  std::vector<double>& t = h.t;
  std::vector<int>& id = h.id;
  const std::vector<double>& ax = h.ax;
  const std::vector<double>& by = h.by;
  if (grid == 0) ray_tests_ = 0;
  std::fill(t.begin(), t.end(), kInf);
  std::fill(id.begin(), id.end(), -1);

  // Candidates: the geoms that can be seen and the pixel rectangle each can cover.
  cand_.clear();
  const Mat3 rt = cam_r_.transpose();
  for (int g = 0; g < m->ngeom; ++g) {
    if (!seen(g)) continue;
    Candidate c{g, -kInf, 0, k.width - 1, 0, k.height - 1};
    const double r = m->geom_rbound[g];
    if (opt_.cull && m->geom_type[g] != mjGEOM_PLANE && r > 0) {
      const Vec3 q = rt * (Vec3(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]) - cam_p_);
      if (!q.allFinite()) continue;                     // a diverged simulation: nothing sensible to see
      if (q.z() + r <= 0) continue;                     // wholly behind the camera
      if (depth_only && q.z() - r > k.far_m) continue;  // its depth could only read "invalid"
      // Margin: hits on the sphere's front may round a hair below q.z − r.
      c.zmin = q.z() - r - 1e-9 * (1.0 + std::abs(q.z()) + r);
      if (q.z() > r * (1.0 + 1e-9) + 1e-12) {  // else the sphere reaches the lens plane: whole image
        double smin, smax;
        tangent_slopes(q.x(), q.z(), r, smin, smax);
        slope_range(smin, smax, k.fx, k.cx, k.width, c.u0, c.u1);
        tangent_slopes(q.y(), q.z(), r, smin, smax);
        slope_range(smin, smax, k.fy, k.cy, k.height, c.v0, c.v1);
        if (c.u0 > c.u1 || c.v0 > c.v1) continue;  // outside the frustum
      }
    }
    cand_.push_back(c);
  }
  // Near to far, so that "a nearer hit is already there" skips most rays of occluded geoms.
  if (opt_.cull)
    std::sort(cand_.begin(), cand_.end(), [](const Candidate& a, const Candidate& b) { return a.zmin < b.zmin; });

  const mjtNum p[3] = {cam_p_.x(), cam_p_.y(), cam_p_.z()};
  const Vec3 c0 = cam_r_.col(0), c1 = cam_r_.col(1), c2 = cam_r_.col(2);
  std::int64_t tests = 0;
  for (const Candidate& c : cand_) {
    const int g = c.geom;
    if (opt_.cull && m->geom_type[g] == mjGEOM_PLANE) {
      tests += plane(d, g, k, h);
      continue;
    }
    const double r = m->geom_rbound[g];
    const bool sphere_test = opt_.cull && m->geom_type[g] != mjGEOM_PLANE && r > 0;
    const Vec3 oc = Vec3(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]) - cam_p_;
    const double r2 = (r * (1.0 + 1e-9) + 1e-12) * (r * (1.0 + 1e-9) + 1e-12);
    for (int v = c.v0; v <= c.v1; ++v) {
      const Vec3 row = c1 * by[std::size_t(v)] + c2;
      const std::size_t base = std::size_t(v) * std::size_t(k.width);
      for (int u = c.u0; u <= c.u1; ++u) {
        const std::size_t i = base + std::size_t(u);
        if (t[i] <= c.zmin) continue;  // something nearer than any point of this geom
        const Vec3 dir = c0 * ax[std::size_t(u)] + row;
        if (sphere_test && oc.cross(dir).squaredNorm() > r2 * dir.squaredNorm()) continue;
        const mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
        ++tests;
        const double x = ray_one(m, d, g, p, vec);
        // The ray's camera-frame z component is 1, so the ray parameter is the depth along optical z.
        if (x >= 0 && x < t[i]) {
          t[i] = x;
          id[i] = g;
        }
      }
    }
  }
  ray_tests_ += tests;
}

// The same test as MuJoCo's plane ray (front face only, within ±size where size > 0), with the ray mapped into
// the plane's frame once per frame instead of once per pixel: planes cover the whole image, so this is the
// single largest cost otherwise.
std::int64_t RayCaster::plane(const mjData* d, int g, const CameraIntrinsics& k, Hits& h) const {
  std::vector<double>& t = h.t;
  std::vector<int>& id = h.id;
  const mjtNum* pos = d->geom_xpos + 3 * g;
  const mjtNum* size = m_->geom_size + 3 * g;
  const Mat3 world_R_plane = world_R_geom(d, g);
  const Mat3 plane_R_cam = world_R_plane.transpose() * cam_r_;
  const Vec3 lp = world_R_plane.transpose() * (cam_p_ - Vec3(pos[0], pos[1], pos[2]));
  if (lp.z() <= 0) return 0;  // behind the plane: no ray reaches its front face
  const Vec3 l0 = plane_R_cam.col(0), l1 = plane_R_cam.col(1), l2 = plane_R_cam.col(2);
  for (int v = 0; v < k.height; ++v) {
    const Vec3 row = l1 * h.by[std::size_t(v)] + l2;
    const std::size_t base = std::size_t(v) * std::size_t(k.width);
    for (int u = 0; u < k.width; ++u) {
      const Vec3 ld = l0 * h.ax[std::size_t(u)] + row;
      if (ld.z() > -mjMINVAL) continue;
      const double x = -lp.z() / ld.z();
      if (size[0] > 0 && std::abs(lp.x() + x * ld.x()) > size[0]) continue;
      if (size[1] > 0 && std::abs(lp.y() + x * ld.y()) > size[1]) continue;
      const std::size_t i = base + std::size_t(u);
      if (x < t[i]) {
        t[i] = x;
        id[i] = g;
      }
    }
  }
  return std::int64_t(k.width) * k.height;
}

void CameraRenderer::surface(const mjData* d, int g, const Vec3& dir, double t, Vec3& normal, double* rho) const {
  const mjModel* m = m_;
  const mjtNum* pos = d->geom_xpos + 3 * g;
  const mjtNum* mat = d->geom_xmat + 9 * g;  // row-major world_R_geom
  const mjtNum* s = m->geom_size + 3 * g;
  const Vec3 w = cam_p_ + t * dir - Vec3(pos[0], pos[1], pos[2]);
  Vec3 q;  // hit in geom coordinates
  for (int j = 0; j < 3; ++j) q[j] = mat[j] * w[0] + mat[3 + j] * w[1] + mat[6 + j] * w[2];
  Vec3 nl;
  bool local = true;
  int box_face = -1;
  switch (m->geom_type[g]) {
    case mjGEOM_PLANE:
      nl = Vec3::UnitZ();
      break;
    case mjGEOM_SPHERE:
      nl = q;
      break;
    case mjGEOM_CAPSULE:
      nl = q - Vec3(0, 0, std::clamp(q.z(), -s[1], s[1]));
      break;
    case mjGEOM_ELLIPSOID:
      nl = Vec3(q.x() / (s[0] * s[0]), q.y() / (s[1] * s[1]), q.z() / (s[2] * s[2]));
      break;
    case mjGEOM_CYLINDER: {
      const double radial = std::sqrt(q.x() * q.x() + q.y() * q.y());
      if (std::abs(radial - s[0]) < std::abs(std::abs(q.z()) - s[1]))
        nl = Vec3(q.x(), q.y(), 0);
      else
        nl = Vec3(0, 0, q.z() >= 0 ? 1.0 : -1.0);
      break;
    }
    case mjGEOM_BOX: {
      // The face is the axis on which the hit is relatively farthest out.
      int best = 0;
      double best_ratio = -1;
      for (int j = 0; j < 3; ++j) {
        const double ratio = std::abs(q[j]) / s[j];
        if (ratio > best_ratio) best_ratio = ratio, best = j;
      }
      nl = Vec3::Zero();
      nl[best] = q[best] >= 0 ? 1.0 : -1.0;
      box_face = q[best] >= 0 ? best : -1;
      break;
    }
    default:  // mesh, height field: the face hit is not reported, so face the ray
      normal = -dir;
      local = false;
      break;
  }
  if (local) {
    for (int i = 0; i < 3; ++i) normal[i] = mat[3 * i] * nl[0] + mat[3 * i + 1] * nl[1] + mat[3 * i + 2] * nl[2];
  }
  const double len = normal.norm();
  normal = len > 0 ? Vec3(normal / len) : Vec3(-dir.normalized());
  if (normal.dot(dir) > 0) normal = -normal;  // seen from inside or from behind: shade the side facing us

  if (rho == nullptr) return;
  *rho = 0.5;
  if (app_ == nullptr) return;
  const GeomAppearance& ga = app_->geoms[std::size_t(g)];
  *rho = ga.albedo;
  if (ga.texture >= 0 && box_face == 2) {
    // appearance.hpp: u along +x from −sx, rows along −y from +sy; nearest texel.
    const Texture& tex = app_->textures[std::size_t(ga.texture)];
    const int col = std::clamp(int(std::floor((q.x() + s[0]) / (2 * s[0]) * tex.width)), 0, tex.width - 1);
    const int row = std::clamp(int(std::floor((s[1] - q.y()) / (2 * s[1]) * tex.height)), 0, tex.height - 1);
    *rho = tex.at(col, row) / 255.0;
  }
}

namespace {
// Ray slopes per column and row of a grid, so that no pixel test divides; the grid's buffers are sized to it.
void size_grid(const CameraIntrinsics& k, std::vector<double>& ax, std::vector<double>& by, std::vector<double>& t,
               std::vector<int>& id) {
  ax.resize(std::size_t(k.width));
  by.resize(std::size_t(k.height));
  for (int u = 0; u < k.width; ++u) ax[std::size_t(u)] = (u + 0.5 - k.cx) / k.fx;
  for (int v = 0; v < k.height; ++v) by[std::size_t(v)] = (v + 0.5 - k.cy) / k.fy;
  t.resize(std::size_t(k.width) * std::size_t(k.height));
  id.resize(t.size());
}
}  // namespace

void CameraRenderer::shade(const mjData* d, const CameraIntrinsics& k, int /*grid*/, const Hits& h, float* cos,
                           float* lit_out) {
  const double background = opt_.background_grey / 255.0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(k.width) + std::size_t(u);
      const int g = h.id[i];
      const double t = h.t[i];
      if (cos != nullptr) cos[i] = 1.0f;
      if (lit_out != nullptr) lit_out[i] = float(background);
      if (g < 0 || (lit_out == nullptr && (t < k.near_m || t > k.far_m))) continue;
      const Vec3 dir = cam_r_.col(0) * h.ax[std::size_t(u)] + cam_r_.col(1) * h.by[std::size_t(v)] + cam_r_.col(2);
      shade_pixel(d, g, dir, t, cos != nullptr ? cos + i : nullptr, lit_out != nullptr ? lit_out + i : nullptr);
    }
  }
}

void CameraRenderer::shade_pixel(const mjData* d, int g, const Vec3& dir, double t, float* cos, float* lit_out) const {
  Vec3 nrm;
  double rho = 0;
  surface(d, g, dir, t, nrm, lit_out != nullptr ? &rho : nullptr);
  if (cos != nullptr) *cos = float(std::abs(nrm.dot(dir)) / dir.norm());
  if (lit_out != nullptr) *lit_out = float(lit(rho, nrm));
}

Status CameraRenderer::render(const mjData* d, const Iso3& world_T_camera, const FrameOutputs& out,
                              const CameraNoise* noise, Rng* rng) {
  if (d == nullptr) return invalid("camera render: null data");
  if (!world_T_camera.matrix().allFinite()) return invalid("camera render: non-finite camera pose");
  Rng* const grey_rng = out.grey_rng != nullptr ? out.grey_rng : rng;
  Rng* const thermal_rng = out.thermal_rng != nullptr ? out.thermal_rng : rng;
  if (noise != nullptr) {
    for (auto [n, what] : {std::pair{&noise->depth, "depth"}, {&noise->grey, "grey"}, {&noise->thermal, "thermal"}}) {
      if (Status st = validate_noise(*n, what); !st) return st;
    }
    if ((noise->depth.type != io::NoiseType::kNone && rng == nullptr) ||
        (noise->grey.type != io::NoiseType::kNone && grey_rng == nullptr) ||
        (noise->thermal.type != io::NoiseType::kNone && thermal_rng == nullptr))
      return invalid("camera render: noise needs an Rng");
    if (!(noise->invalid_pixel_fraction >= 0 && noise->invalid_pixel_fraction < 1))
      return invalid("camera render: invalid_pixel_fraction must be in [0, 1)");
    if (noise->invalid_pixel_fraction > 0 && rng == nullptr)
      return invalid("camera render: invalid_pixel_fraction needs an Rng");
  }
  cam_p_ = world_T_camera.translation();
  cam_r_ = world_T_camera.linear();
  light_ = opt_.light.towards_light.normalized();
  if (opt_.light.in_camera_frame) light_ = cam_r_ * light_;
  const CameraIntrinsics& k = k_;
  const int W = k.width, H = k.height;
  const std::size_t n = std::size_t(W) * std::size_t(H);
  const bool depth_only =
      out.depth != nullptr && out.grey == nullptr && out.thermal == nullptr && out.geom_id == nullptr;
  size_grid(k, main_.ax, main_.by, main_.t, main_.id);
  visibility(d, k, 0, depth_only, main_);
  const std::vector<double>& best_t = main_.t;
  const std::vector<int>& best_id = main_.id;

  if (out.geom_id != nullptr) {
    out.geom_id->width = W, out.geom_id->height = H;
    out.geom_id->pixels.assign(best_id.begin(), best_id.end());
  }

  const int ss = opt_.grey_supersample;
  const bool grey1 = out.grey != nullptr && ss == 1;
  const bool grazing = out.depth != nullptr && opt_.grazing_cos > 0;
  // One surface evaluation per pixel serves both the grazing test and single-ray shading.
  if (grey1 || grazing) {
    cos_.resize(n);
    lit_.resize(n);
    shade(d, k, 0, main_, grazing ? cos_.data() : nullptr, grey1 ? lit_.data() : nullptr);
  }

  if (out.depth != nullptr) {
    DepthImage& img = *out.depth;
    img.width = W, img.height = H;
    img.pixels.resize(n);
    const float* dz = noise != nullptr ? frame_noise(noise->depth, rng, n, noise_) : nullptr;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = best_t[i];
      const bool valid = best_id[i] >= 0 && t >= k.near_m && t <= k.far_m && (!grazing || cos_[i] >= opt_.grazing_cos);
      double z = valid ? t : 0.0;
      if (dz != nullptr && valid) {
        z += double(dz[i]);
        if (!(z > 0)) z = 0.0;
      }
      img.pixels[i] = float(z);
    }
    // Dropouts: independent per pixel with probability p, drawn as the gaps between them.
    if (noise != nullptr && noise->invalid_pixel_fraction > 0) {
      for (std::uint64_t i = rng->fast_geometric(noise->invalid_pixel_fraction); i < n;
           i += 1 + rng->fast_geometric(noise->invalid_pixel_fraction))
        img.pixels[std::size_t(i)] = 0.0f;
    }
  }

  if (out.grey != nullptr) {
    GreyImage& img = *out.grey;
    img.width = W, img.height = H;
    img.pixels.resize(n);
    const float* dg = noise != nullptr ? frame_noise(noise->grey, grey_rng, n, noise_) : nullptr;
    auto store = [&](std::size_t i, double g) {
      if (dg != nullptr) g += double(dg[i]);
      img.pixels[i] = std::uint8_t(std::clamp(g, 0.0, 255.0) + 0.5);  // to nearest, halves up (g >= 0)
    };
    if (ss > 1) {
      CameraIntrinsics ks = k;
      ks.width = W * ss, ks.height = H * ss;
      ks.fx = k.fx * ss, ks.fy = k.fy * ss, ks.cx = k.cx * ss, ks.cy = k.cy * ss;
      size_grid(ks, ss_.ax, ss_.by, ss_.t, ss_.id);
      visibility(d, ks, 1, false, ss_);
      ss_lit_.resize(ss_.t.size());
      shade(d, ks, 1, ss_, nullptr, ss_lit_.data());
      for (int v = 0; v < H; ++v) {
        for (int u = 0; u < W; ++u) {
          double sum = 0;
          for (int j = 0; j < ss; ++j) {
            const std::size_t row = std::size_t(v * ss + j) * std::size_t(ks.width) + std::size_t(u * ss);
            for (int i = 0; i < ss; ++i) sum += ss_lit_[row + std::size_t(i)];
          }
          store(std::size_t(v) * std::size_t(W) + std::size_t(u), 255.0 * sum / (ss * ss));
        }
      }
    } else {
      for (std::size_t i = 0; i < n; ++i) store(i, 255.0 * lit_[i]);
    }
  }

  if (out.thermal != nullptr) {
    ThermalImage& img = *out.thermal;
    img.width = W, img.height = H;
    img.pixels.resize(n);
    const float ambient = app_ != nullptr ? app_->ambient_temperature_C : 22.0f;
    const float* dc = noise != nullptr ? frame_noise(noise->thermal, thermal_rng, n, noise_) : nullptr;
    for (std::size_t i = 0; i < n; ++i) {
      const int g = best_id[i];
      double c = g < 0 ? ambient : (app_ != nullptr ? app_->geoms[std::size_t(g)].temperature_C : 22.0);
      if (dc != nullptr) c += double(dc[i]);
      img.pixels[i] = float(c);
    }
  }
  return {};
}

Status depth_by_mj_ray(const mjModel* m, const mjData* d, const CameraIntrinsics& k, const Iso3& world_T_camera,
                       const RenderOptions& options, DepthImage& depth, std::vector<double>* raw) {
  if (m == nullptr || d == nullptr) return invalid("depth_by_mj_ray: null model or data");
  if (Status st = validate(k); !st) return st;
  mjtByte groups[mjNGROUP];
  for (int g = 0; g < mjNGROUP; ++g) groups[g] = mjtByte((options.geom_groups >> g) & 1u);
  const Vec3 p = world_T_camera.translation();
  const Mat3 r = world_T_camera.linear();
  const mjtNum pnt[3] = {p.x(), p.y(), p.z()};
  depth.width = k.width, depth.height = k.height;
  depth.pixels.resize(std::size_t(k.width) * std::size_t(k.height));
  if (raw != nullptr) raw->resize(depth.pixels.size());
  for (int v = 0; v < k.height; ++v) {
    const double b = (v + 0.5 - k.cy) / k.fy;
    const Vec3 row = r.col(1) * b + r.col(2);
    for (int u = 0; u < k.width; ++u) {
      const Vec3 dir = r.col(0) * ((u + 0.5 - k.cx) / k.fx) + row;
      const mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
      int id = -1;
      const double x = mj_ray(m, d, pnt, vec, groups, 1, options.exclude_body, &id);
      const std::size_t i = std::size_t(v) * std::size_t(k.width) + std::size_t(u);
      depth.pixels[i] = (id >= 0 && x >= k.near_m && x <= k.far_m) ? float(x) : 0.0f;
      if (raw != nullptr) (*raw)[i] = id >= 0 ? x : kInf;
    }
  }
  return {};
}

}  // namespace cellmate::sim
