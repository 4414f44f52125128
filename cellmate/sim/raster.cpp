// cellmate/sim/raster.cpp — the z-buffer camera (see raster.hpp for the design, camera.hpp for the contract).
#include "cellmate/sim/raster.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cellmate::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kZClip = 1e-6;         // m: the near clip; the caster sees hits at any depth >= 0
constexpr std::int64_t kSub = 256;      // fixed-point steps per pixel
constexpr double kMaxFacetError = 0.5;  // px: the largest gap between a facet and the true curved surface
constexpr int kSegments[4] = {8, 16, 32, 64};
enum Kind { kFlat = 0, kFacing = 1, kGeneral = 2 };

int add_vertex(std::vector<float>& v, double x, double y, double z, double s) {
  v.insert(v.end(), {float(x), float(y), float(z), float(s)});
  return int(v.size() / 4) - 1;
}

void add_quad(std::vector<int>& t, std::vector<std::int8_t>& tag, int a, int b, int c, int d, std::int8_t f = 0) {
  t.insert(t.end(), {a, b, c, a, c, d});
  tag.insert(tag.end(), {f, f});
}

// Rings of n vertices at polar angles theta, each with its capsule half s; consecutive rings joined by quads.
void rings(std::vector<float>& v, std::vector<int>& t, std::vector<std::int8_t>& tag,
           const std::vector<std::pair<double, double>>& theta_s, int n) {
  const int first = int(v.size() / 4);
  for (const auto& [theta, s] : theta_s) {
    for (int i = 0; i < n; ++i) {
      const double phi = 2.0 * M_PI * i / n;
      add_vertex(v, std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta), s);
    }
  }
  for (std::size_t r = 0; r + 1 < theta_s.size(); ++r) {
    const int a = first + int(r) * n, b = a + n;
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      add_quad(t, tag, a + i, a + j, b + j, b + i);
    }
  }
}

}  // namespace

void Rasterizer::build_shapes() {
  const mjModel* m = m_;
  auto new_shape = [&] {
    shapes_.emplace_back();
    return int(shapes_.size()) - 1;
  };
  // Shared unit shapes: cube, quad, and per level a sphere, a capsule and a cylinder.
  const int cube = new_shape();
  {
    Shape& s = shapes_[std::size_t(cube)];
    for (int i = 0; i < 8; ++i) add_vertex(s.vert, i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1, 0);
    for (int axis = 0; axis < 3; ++axis) {
      const int p = 1 << ((axis + 1) % 3), q = 1 << ((axis + 2) % 3);
      for (int side = 0; side < 2; ++side) {
        const int base = side << axis;
        add_quad(s.tri, s.tag, base, base | p, base | p | q, base | q, std::int8_t(axis == 2 && side == 1));
      }
    }
  }
  const int quad = new_shape();
  {
    Shape& s = shapes_[std::size_t(quad)];
    for (int i = 0; i < 4; ++i) add_vertex(s.vert, i == 1 || i == 2 ? 1 : -1, i >= 2 ? 1 : -1, 0, 0);
    add_quad(s.tri, s.tag, 0, 1, 2, 3);
  }
  int sphere[4], capsule[4], cylinder[4];
  for (int l = 0; l < 4; ++l) {
    const int n = kSegments[l];
    std::vector<std::pair<double, double>> ts, tc;
    for (int j = 0; j <= n / 2; ++j) ts.emplace_back(M_PI * j / (n / 2), 0.0);
    for (int j = 0; j <= n / 4; ++j) tc.emplace_back(M_PI * j / (n / 2), 1.0);
    for (int j = n / 4; j <= n / 2; ++j) tc.emplace_back(M_PI * j / (n / 2), -1.0);
    sphere[l] = new_shape();
    rings(shapes_[std::size_t(sphere[l])].vert, shapes_[std::size_t(sphere[l])].tri,
          shapes_[std::size_t(sphere[l])].tag, ts, n);
    capsule[l] = new_shape();
    rings(shapes_[std::size_t(capsule[l])].vert, shapes_[std::size_t(capsule[l])].tri,
          shapes_[std::size_t(capsule[l])].tag, tc, n);
    cylinder[l] = new_shape();
    Shape& s = shapes_[std::size_t(cylinder[l])];
    for (int i = 0; i < n; ++i) {
      const double phi = 2.0 * M_PI * i / n;
      add_vertex(s.vert, std::cos(phi), std::sin(phi), 1, 0);
      add_vertex(s.vert, std::cos(phi), std::sin(phi), -1, 0);
    }
    const int top = add_vertex(s.vert, 0, 0, 1, 0), bottom = add_vertex(s.vert, 0, 0, -1, 0);
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      add_quad(s.tri, s.tag, 2 * i, 2 * j, 2 * j + 1, 2 * i + 1);
      s.tri.insert(s.tri.end(), {top, 2 * i, 2 * j, bottom, 2 * j + 1, 2 * i + 1});
      s.tag.insert(s.tag.end(), {2, 2});
    }
  }

  geoms_.assign(std::size_t(m->ngeom), GeomShape{});
  std::vector<int> mesh_shape(std::size_t(m->nmesh), -1), hfield_shape(std::size_t(m->nhfield), -1);
  for (int g = 0; g < m->ngeom; ++g) {
    GeomShape& gs = geoms_[std::size_t(g)];
    const mjtNum* size = m->geom_size + 3 * g;
    auto levels = [&](const int* shape, double sx, double sy, double sz, double off, double radius) {
      for (int l = 0; l < 4; ++l) gs.lod[l] = shape[l];
      gs.scale[0] = float(sx), gs.scale[1] = float(sy), gs.scale[2] = float(sz);
      gs.offset_z = float(off);
      gs.radius = float(radius);
      gs.curved = gs.convex = true;
    };
    switch (m->geom_type[g]) {
      case mjGEOM_PLANE:
        if (size[0] > 0 && size[1] > 0) {
          gs.lod[0] = quad;
          gs.scale[0] = float(size[0]), gs.scale[1] = float(size[1]);
          gs.front_only = true;
        } else {
          gs.analytic_plane = true;
        }
        break;
      case mjGEOM_SPHERE:
        levels(sphere, size[0], size[0], size[0], 0, size[0]);
        break;
      case mjGEOM_ELLIPSOID:
        levels(sphere, size[0], size[1], size[2], 0, std::max({size[0], size[1], size[2]}));
        break;
      case mjGEOM_CAPSULE:
        levels(capsule, size[0], size[0], size[0], size[1], size[0]);
        break;
      case mjGEOM_CYLINDER:
        levels(cylinder, size[0], size[0], size[1], 0, size[0]);
        break;
      case mjGEOM_BOX:
        gs.lod[0] = cube;
        gs.scale[0] = float(size[0]), gs.scale[1] = float(size[1]), gs.scale[2] = float(size[2]);
        gs.convex = true;
        break;
      case mjGEOM_MESH: {
        const int id = m->geom_dataid[g];
        if (id < 0) break;
        if (mesh_shape[std::size_t(id)] < 0) {
          mesh_shape[std::size_t(id)] = new_shape();
          Shape& s = shapes_.back();
          const float* vert = m->mesh_vert + 3 * m->mesh_vertadr[id];
          for (int i = 0; i < m->mesh_vertnum[id]; ++i)
            add_vertex(s.vert, vert[3 * i], vert[3 * i + 1], vert[3 * i + 2], 0);
          const int* face = m->mesh_face + 3 * m->mesh_faceadr[id];
          s.tri.assign(face, face + 3 * m->mesh_facenum[id]);
          s.tag.assign(std::size_t(m->mesh_facenum[id]), 0);
        }
        gs.lod[0] = mesh_shape[std::size_t(id)];
        gs.facing = true;
        break;
      }
      case mjGEOM_HFIELD: {
        const int id = m->geom_dataid[g];
        if (id < 0) break;
        if (hfield_shape[std::size_t(id)] < 0) {
          // Top grid (x along columns, y along rows, from −size to +size), the four sides and the base at −size[3].
          hfield_shape[std::size_t(id)] = new_shape();
          Shape& s = shapes_.back();
          const mjtNum* hs = m->hfield_size + 4 * id;
          const int nr = m->hfield_nrow[id], nc = m->hfield_ncol[id];
          const float* data = m->hfield_data + m->hfield_adr[id];
          for (int r = 0; r < nr; ++r)
            for (int c = 0; c < nc; ++c)
              add_vertex(s.vert, (2.0 * c / (nc - 1) - 1) * hs[0], (2.0 * r / (nr - 1) - 1) * hs[1],
                         data[r * nc + c] * hs[2], 0);
          for (int r = 0; r + 1 < nr; ++r)
            for (int c = 0; c + 1 < nc; ++c)
              add_quad(s.tri, s.tag, r * nc + c, r * nc + c + 1, (r + 1) * nc + c + 1, (r + 1) * nc + c);
          // The boundary, counter-clockwise, and its copy on the base.
          std::vector<int> ring;
          for (int c = 0; c < nc - 1; ++c) ring.push_back(c);
          for (int r = 0; r < nr - 1; ++r) ring.push_back(r * nc + nc - 1);
          for (int c = nc - 1; c > 0; --c) ring.push_back((nr - 1) * nc + c);
          for (int r = nr - 1; r > 0; --r) ring.push_back(r * nc);
          const int base = int(s.vert.size() / 4);
          for (int i : ring) add_vertex(s.vert, s.vert[std::size_t(4 * i)], s.vert[std::size_t(4 * i + 1)], -hs[3], 0);
          const int nring = int(ring.size());
          for (int i = 0; i < nring; ++i) {
            const int j = (i + 1) % nring;
            add_quad(s.tri, s.tag, ring[std::size_t(i)], ring[std::size_t(j)], base + j, base + i);
          }
          for (int i = 1; i + 1 < nring; ++i) s.tri.insert(s.tri.end(), {base, base + i + 1, base + i});
          s.tag.resize(s.tri.size() / 3, 0);
        }
        gs.lod[0] = hfield_shape[std::size_t(id)];
        gs.facing = true;
        break;
      }
      default:  // a geom type this MuJoCo does not have yet: not drawn
        break;
    }
  }
  // Fixed capacities: the most faces one frame can set up, the most vertices of one shape.
  std::size_t faces = 0, verts = 0;
  for (const GeomShape& gs : geoms_) {
    int last = -1;
    for (int l : gs.lod)
      if (l >= 0) last = l;
    faces += last >= 0 ? shapes_[std::size_t(last)].tri.size() / 3 : 1;
  }
  for (const Shape& s : shapes_) verts = std::max(verts, s.vert.size() / 4);
  faces_.resize(faces);
  vc_.resize(3 * verts);
  curved_.assign(std::size_t(m->ngeom), Curved{});
}

Result<Rasterizer> Rasterizer::create(const mjModel* model, const SceneAppearance* appearance,
                                      const CameraIntrinsics& intrinsics, const RenderOptions& options) {
  Rasterizer r;
  if (Status st = r.init("Rasterizer", model, appearance, intrinsics, options); !st) return st.error();
  r.build_shapes();
  return r;
}

int Rasterizer::add_face(int g, const double n[3], double nd, int kind, bool refine) {
  if (nfaces_ >= faces_.size()) return -1;  // cannot happen: the capacity is the largest frame's
  Face& f = faces_[nfaces_];
  f.n[0] = n[0], f.n[1] = n[1], f.n[2] = n[2];
  f.nd = nd;
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const double s = (nd > 0 ? -1.0 : 1.0) / len;  // unit, turned towards the camera (n · p < 0 on the face)
  const Vec3 nc(n[0] * s, n[1] * s, n[2] * s);
  f.nc[0] = float(nc.x()), f.nc[1] = float(nc.y()), f.nc[2] = float(nc.z());
  const double rho = app_ != nullptr ? double(app_->geoms[std::size_t(g)].albedo) : 0.5;
  f.lit = kind == kFlat ? float(lit(rho, cam_r_ * nc)) : float(rho);
  f.geom = g;
  f.kind = kind;
  f.refine = refine;
  return int(nfaces_++);
}

// Clips the convex polygon p (camera frame) against z >= kZClip and the guard band, projects it, snaps it to
// 1/kSub pixel and fills it as a fan: pixel (u, v) is covered when its centre (u + 0.5, v + 0.5) is inside, edges
// by the top-left rule, and kept when its 1/z beats the z-buffer.
void Rasterizer::fill_polygon(const CameraIntrinsics& k, const double (*in)[3], int nv, int face, Grid& grid) {
  const Face& f = faces_[std::size_t(face)];
  // Guard band: a quarter of the image beyond each side, so that few triangles need side clipping.
  const double gx = 0.25 * k.width + 2, gy = 0.25 * k.height + 2;
  const double alo = (-gx - k.cx) / k.fx, ahi = (k.width + gx - k.cx) / k.fx;
  const double blo = (-gy - k.cy) / k.fy, bhi = (k.height + gy - k.cy) / k.fy;
  auto dist = [&](int plane, const double* p) {
    switch (plane) {
      case 0:
        return p[2] - kZClip;
      case 1:
        return p[0] - alo * p[2];
      case 2:
        return ahi * p[2] - p[0];
      case 3:
        return p[1] - blo * p[2];
      default:
        return bhi * p[2] - p[1];
    }
  };
  double buf[2][12][3];
  const double(*poly)[3] = in;
  int n = nv;
  unsigned any = 0, all = 31;
  for (int i = 0; i < nv; ++i) {
    unsigned code = 0;
    for (int c = 0; c < 5; ++c) code |= unsigned(dist(c, in[i]) < 0) << c;
    any |= code, all &= code;
  }
  if (all != 0) return;  // wholly outside one plane
  if (any != 0) {
    int cur = 0;
    for (int c = 0; c < 5 && n > 0; ++c) {
      if (!((any >> c) & 1u)) continue;
      double(*out)[3] = buf[cur];
      int m = 0;
      for (int i = 0; i < n; ++i) {
        const double* a = poly[i];
        const double* b = poly[(i + 1) % n];
        const double da = dist(c, a), db = dist(c, b);
        if (da >= 0) {
          out[m][0] = a[0], out[m][1] = a[1], out[m][2] = a[2], ++m;
        }
        if ((da >= 0) != (db >= 0)) {
          const double s = da / (da - db);
          for (int j = 0; j < 3; ++j) out[m][j] = a[j] + s * (b[j] - a[j]);
          ++m;
        }
      }
      poly = out;
      n = m;
      cur ^= 1;
    }
    if (n < 3) return;
  }
  std::int64_t X[12], Y[12];
  for (int i = 0; i < n; ++i) {
    const double z = poly[i][2];
    X[i] = std::llround((k.fx * poly[i][0] / z + k.cx) * double(kSub));
    Y[i] = std::llround((k.fy * poly[i][1] / z + k.cy) * double(kSub));
  }
  // 1/z at pixel centres, affine in (u, v) on the face's plane n · p = nd.
  const double A = f.n[0] / (k.fx * f.nd), B = f.n[1] / (k.fy * f.nd);
  const double C = (f.n[2] - f.n[0] * k.cx / k.fx - f.n[1] * k.cy / k.fy) / f.nd + 0.5 * A + 0.5 * B;
  const float wa = float(A), wb = float(B), wc = float(C);
  const int W = grid.width, H = grid.height;
  auto floor_div = [](std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
  for (int t = 1; t + 1 < n; ++t) {
    std::int64_t x0 = X[0], y0 = Y[0], x1 = X[t], y1 = Y[t], x2 = X[t + 1], y2 = Y[t + 1];
    std::int64_t area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0);
    if (area == 0) continue;
    if (area < 0) std::swap(x1, x2), std::swap(y1, y2);
    // Pixel range whose centres kSub·u + kSub/2 lie in the bounding box.
    const std::int64_t minx = std::min({x0, x1, x2}), maxx = std::max({x0, x1, x2});
    const std::int64_t miny = std::min({y0, y1, y2}), maxy = std::max({y0, y1, y2});
    const int u0 = int(std::max<std::int64_t>(0, -floor_div(-(minx - kSub / 2), kSub)));
    const int u1 = int(std::min<std::int64_t>(W - 1, floor_div(maxx - kSub / 2, kSub)));
    const int v0 = int(std::max<std::int64_t>(0, -floor_div(-(miny - kSub / 2), kSub)));
    const int v1 = int(std::min<std::int64_t>(H - 1, floor_div(maxy - kSub / 2, kSub)));
    if (u0 > u1 || v0 > v1) continue;
    ++triangles_;
    // Edge a→b: E(P) = (xb − xa)(Py − ya) − (yb − ya)(Px − xa) > 0 inside; on the edge, top-left edges only.
    const std::int64_t px = kSub * u0 + kSub / 2, py = kSub * v0 + kSub / 2;
    std::int64_t row[3], du[3], dv[3];
    const std::int64_t ex[3][4] = {{x0, y0, x1, y1}, {x1, y1, x2, y2}, {x2, y2, x0, y0}};
    for (int e = 0; e < 3; ++e) {
      const std::int64_t dx = ex[e][2] - ex[e][0], dy = ex[e][3] - ex[e][1];
      const bool top_left = dy < 0 || (dy == 0 && dx > 0);
      row[e] = dx * (py - ex[e][1]) - dy * (px - ex[e][0]) - (top_left ? 0 : 1);
      du[e] = -dy * kSub;
      dv[e] = dx * kSub;
    }
    for (int v = v0; v <= v1; ++v) {
      std::int64_t e0 = row[0], e1 = row[1], e2 = row[2];
      float* zrow = grid.w.data() + std::size_t(v) * std::size_t(W);
      int* frow = grid.face.data() + std::size_t(v) * std::size_t(W);
      const float wv = wb * float(v) + wc;
      for (int u = u0; u <= u1; ++u) {
        if ((e0 | e1 | e2) >= 0) {
          const float w = wa * float(u) + wv;
          if (w > zrow[u]) zrow[u] = w, frow[u] = face;
        }
        e0 += du[0], e1 += du[1], e2 += du[2];
      }
      row[0] += dv[0], row[1] += dv[1], row[2] += dv[2];
    }
  }
}

void Rasterizer::draw_geom(const mjData* d, const CameraIntrinsics& k, int g, bool depth_only, Grid& grid) {
  const GeomShape& gs = geoms_[std::size_t(g)];
  if (gs.lod[0] < 0) return;
  const mjtNum* pos = d->geom_xpos + 3 * g;
  const Mat3 rt = cam_r_.transpose();
  const Vec3 q = rt * (Vec3(pos[0], pos[1], pos[2]) - cam_p_);
  if (!q.allFinite()) return;  // a diverged simulation: nothing sensible to see
  const double r = m_->geom_rbound[g];
  if (r > 0) {
    if (q.z() + r <= kZClip) return;
    if (depth_only && q.z() - r > k.far_m) return;
    // Side planes of the frustum through the image borders (unit inward normals).
    const double a0 = -k.cx / k.fx, a1 = (k.width - k.cx) / k.fx;
    const double b0 = -k.cy / k.fy, b1 = (k.height - k.cy) / k.fy;
    if ((q.x() - a0 * q.z()) < -r * std::sqrt(1 + a0 * a0)) return;
    if ((a1 * q.z() - q.x()) < -r * std::sqrt(1 + a1 * a1)) return;
    if ((q.y() - b0 * q.z()) < -r * std::sqrt(1 + b0 * b0)) return;
    if ((b1 * q.z() - q.y()) < -r * std::sqrt(1 + b1 * b1)) return;
  }
  const Mat3 M = rt * world_R_geom(d, g);
  if (!M.allFinite()) return;
  if (gs.curved) {
    const int type = m_->geom_type[g];
    Curved& c = curved_[std::size_t(g)];
    c.type = type == mjGEOM_SPHERE || type == mjGEOM_CAPSULE || type == mjGEOM_CYLINDER ? type : -1;
    c.r = m_->geom_size[3 * g], c.h = m_->geom_size[3 * g + 1];
    const Mat3 Mt = M.transpose();  // geom_R_camera
    c.o = -(Mt * q), c.d0 = Mt.col(0), c.d1 = Mt.col(1), c.d2 = Mt.col(2), c.M = M;
  }
  int level = 0;
  if (gs.lod[1] >= 0) {
    const double f = std::max(k.fx, k.fy), z = std::max(q.z() - r, 1e-3);
    while (level < 3 && f * gs.radius * (1 - std::cos(M_PI / kSegments[level])) / z > kMaxFacetError) ++level;
  }
  const Shape& s = shapes_[std::size_t(gs.lod[level])];
  const std::size_t nv = s.vert.size() / 4;
  for (std::size_t i = 0; i < nv; ++i) {
    const float* v = s.vert.data() + 4 * i;
    const Vec3 pl(double(gs.scale[0]) * v[0], double(gs.scale[1]) * v[1],
                  double(gs.scale[2]) * v[2] + double(v[3]) * gs.offset_z);
    const Vec3 pc = M * pl + q;
    vc_[3 * i] = pc.x(), vc_[3 * i + 1] = pc.y(), vc_[3 * i + 2] = pc.z();
  }
  const bool cull_back = gs.front_only || (gs.convex && q.norm() > r);
  const Vec3 plane_z = M.col(2);
  const bool textured = app_ != nullptr && app_->geoms[std::size_t(g)].texture >= 0;
  const std::size_t nt = s.tri.size() / 3;
  for (std::size_t t = 0; t < nt; ++t) {
    double p[3][3];
    for (int j = 0; j < 3; ++j) {
      const double* src = vc_.data() + 3 * std::size_t(s.tri[3 * t + std::size_t(j)]);
      p[j][0] = src[0], p[j][1] = src[1], p[j][2] = src[2];
    }
    const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;
    // Outward: away from the centre for convex primitives, along local +z for planes.
    const double out = gs.front_only ? n[0] * plane_z.x() + n[1] * plane_z.y() + n[2] * plane_z.z()
                                     : n[0] * (p[0][0] - q.x()) + n[1] * (p[0][1] - q.y()) + n[2] * (p[0][2] - q.z());
    if ((gs.convex || gs.front_only) && out < 0) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];
    const double nd = n[0] * p[0][0] + n[1] * p[0][1] + n[2] * p[0][2];
    if (nd == 0) continue;              // seen edge-on
    if (cull_back && nd > 0) continue;  // the camera is behind this face
    // A cylinder's cap lies on the true surface: its plane gives the exact depth and normal, as a box's face does.
    const bool curved = gs.curved && s.tag[t] != 2;
    const int kind = curved || (textured && s.tag[t] == 1) ? kGeneral : gs.facing ? kFacing : kFlat;
    const int face = add_face(g, n, nd, kind, curved);
    if (face >= 0) fill_polygon(k, p, 3, face, grid);
  }
}

// A plane with an infinite side: its 1/z is affine over the whole image; front face only, within ±size where
// size > 0 (MuJoCo's rule, as RayCaster::plane).
void Rasterizer::draw_plane(const mjData* d, const CameraIntrinsics& k, int g, Grid& grid) {
  const mjtNum* pos = d->geom_xpos + 3 * g;
  const mjtNum* size = m_->geom_size + 3 * g;
  const Mat3 world_R_plane = world_R_geom(d, g);
  const Mat3 rt = cam_r_.transpose();
  const Vec3 q = rt * (Vec3(pos[0], pos[1], pos[2]) - cam_p_);
  const Vec3 nz = rt * world_R_plane.col(2);
  const double nd = nz.dot(q);
  if (!(nd < 0)) return;  // behind the plane (or non-finite): no ray reaches its front face
  const double n[3] = {nz.x(), nz.y(), nz.z()};
  const int face = add_face(g, n, nd, kFlat, false);
  if (face < 0) return;
  const double A = n[0] / (k.fx * nd), B = n[1] / (k.fy * nd);
  const double C = (n[2] - n[0] * k.cx / k.fx - n[1] * k.cy / k.fy) / nd + 0.5 * A + 0.5 * B;
  const float wa = float(A), wb = float(B), wc = float(C);
  const bool bounded = size[0] > 0 || size[1] > 0;
  const Mat3 plane_R_cam = world_R_plane.transpose() * cam_r_;
  const Vec3 lp = world_R_plane.transpose() * (cam_p_ - Vec3(pos[0], pos[1], pos[2]));
  const int W = grid.width, H = grid.height;
  for (int v = 0; v < H; ++v) {
    float* zrow = grid.w.data() + std::size_t(v) * std::size_t(W);
    int* frow = grid.face.data() + std::size_t(v) * std::size_t(W);
    const float wv = wb * float(v) + wc;
    const double b = (v + 0.5 - k.cy) / k.fy;
    for (int u = 0; u < W; ++u) {
      const float w = wa * float(u) + wv;
      if (!(w > zrow[u])) continue;
      if (bounded) {
        const Vec3 ld = plane_R_cam * Vec3((u + 0.5 - k.cx) / k.fx, b, 1.0);
        const double x = -lp.z() / ld.z();
        if (size[0] > 0 && std::abs(lp.x() + x * ld.x()) > size[0]) continue;
        if (size[1] > 0 && std::abs(lp.y() + x * ld.y()) > size[1]) continue;
      }
      zrow[u] = w, frow[u] = face;
    }
  }
}

void Rasterizer::visibility(const mjData* d, const CameraIntrinsics& k, int gi, bool depth_only, Hits& h) {
  Grid& grid = grid_[gi];
  const int W = k.width, H = k.height;
  const std::size_t n = std::size_t(W) * std::size_t(H);
  if (grid.width != W || grid.height != H) {
    grid.width = W, grid.height = H;
    grid.w.resize(n);
    grid.face.resize(n);
    grid.inv_len.resize(n);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const double a = h.ax[std::size_t(u)], b = h.by[std::size_t(v)];
        grid.inv_len[std::size_t(v) * std::size_t(W) + std::size_t(u)] = float(1.0 / std::sqrt(a * a + b * b + 1));
      }
  }
  std::fill(grid.w.begin(), grid.w.end(), 0.0f);
  std::fill(grid.face.begin(), grid.face.end(), -1);
  nfaces_ = 0;
  if (gi == 0) triangles_ = 0;
  for (Curved& c : curved_) c.type = -1;
  part_.resize(n);
  light_c_ = cam_r_.transpose() * light_;
  for (int g = 0; g < m_->ngeom; ++g) {
    if (!seen(g)) continue;
    if (geoms_[std::size_t(g)].analytic_plane)
      draw_plane(d, k, g, grid);
    else
      draw_geom(d, k, g, depth_only, grid);
  }
  // Depth in double from the face's plane, or from MuJoCo's ray test on curved primitives.
  const Vec3 c0 = cam_r_.col(0), c1 = cam_r_.col(1), c2 = cam_r_.col(2);
  for (int v = 0; v < H; ++v) {
    const double b = h.by[std::size_t(v)];
    const std::size_t base = std::size_t(v) * std::size_t(W);
    for (int u = 0; u < W; ++u) {
      const std::size_t i = base + std::size_t(u);
      const int fi = grid.face[i];
      if (fi < 0) {
        h.t[i] = kInf;
        h.id[i] = -1;
        continue;
      }
      const Face& f = faces_[std::size_t(fi)];
      const double a = h.ax[std::size_t(u)];
      double t = f.nd / (f.n[0] * a + f.n[1] * b + f.n[2]);
      if (f.refine) {
        const Curved& c = curved_[std::size_t(f.geom)];
        double x = -1;
        int part = 0;
        if (c.type >= 0) {
          x = curved_hit(c, a, b, &part);
        } else {
          const Vec3 row = c1 * b + c2;
          const Vec3 dir = c0 * a + row;  // the caster's expression, so the same ray to the bit
          x = ray(d, f.geom, dir);
        }
        if (x >= 0) t = x;
        part_[i] = std::int8_t(x >= 0 ? part : -1);  // −1: the facet's plane (no hit: a silhouette pixel)
      }
      h.t[i] = t;
      h.id[i] = f.geom;
    }
  }
}

void Rasterizer::shade(const mjData* d, const CameraIntrinsics& k, int gi, const Hits& h, float* cos, float* lit_out) {
  const Grid& grid = grid_[gi];
  const float background = float(opt_.background_grey / 255.0);
  const float amb = float(opt_.light.ambient), dif = float(opt_.light.diffuse);
  const float lx = float(light_c_.x()), ly = float(light_c_.y()), lz = float(light_c_.z());
  const int W = k.width;
  for (int v = 0; v < k.height; ++v) {
    const float b = float(h.by[std::size_t(v)]);
    for (int u = 0; u < W; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(W) + std::size_t(u);
      const int fi = grid.face[i];
      if (fi < 0) {
        if (cos != nullptr) cos[i] = 1.0f;
        if (lit_out != nullptr) lit_out[i] = background;
        continue;
      }
      const Face& f = faces_[std::size_t(fi)];
      const float a = float(h.ax[std::size_t(u)]);
      switch (f.kind) {
        case kFlat:
          if (cos != nullptr) cos[i] = std::abs(f.nc[0] * a + f.nc[1] * b + f.nc[2]) * grid.inv_len[i];
          if (lit_out != nullptr) lit_out[i] = f.lit;
          break;
        case kFacing:  // normal = −ray, as the caster shades meshes and height fields
          if (cos != nullptr) cos[i] = 1.0f;
          if (lit_out != nullptr)
            lit_out[i] = f.lit * (amb + dif * std::max(0.0f, -(lx * a + ly * b + lz) * grid.inv_len[i]));
          break;
        default: {
          const double t = h.t[i];
          if (lit_out == nullptr && (t < k.near_m || t > k.far_m)) {
            if (cos != nullptr) cos[i] = 1.0f;
            break;
          }
          const Curved& c = curved_[std::size_t(f.geom)];
          if (f.refine && c.type >= 0 && part_[i] >= 0) {  // the hit's own normal, in the camera frame
            const double ad = h.ax[std::size_t(u)], bd = h.by[std::size_t(v)];
            const Vec3 nrm = curved_normal(c, ad, bd, t, part_[i]);
            if (cos != nullptr)
              cos[i] = float(std::abs(nrm.x() * ad + nrm.y() * bd + nrm.z()) * double(grid.inv_len[i]));
            if (lit_out != nullptr) {
              const double rho = app_ != nullptr ? double(app_->geoms[std::size_t(f.geom)].albedo) : 0.5;
              lit_out[i] = float(lit(rho, cam_r_ * nrm));
            }
            break;
          }
          const Vec3 dir = cam_r_.col(0) * h.ax[std::size_t(u)] + cam_r_.col(1) * h.by[std::size_t(v)] + cam_r_.col(2);
          shade_pixel(d, f.geom, dir, t, cos != nullptr ? cos + i : nullptr,
                      lit_out != nullptr ? lit_out + i : nullptr);
        }
      }
    }
  }
}

double Rasterizer::curved_hit(const Curved& c, double a, double b, int* part) noexcept {
  const Vec3 d = c.d0 * a + c.d1 * b + c.d2;
  const Vec3& o = c.o;
  double best = -1;
  auto keep = [&](double t, int p) {
    if (t >= 0 && (best < 0 || t < best)) best = t, *part = p;
  };
  // Roots of A t² + 2 B t + C = 0, both kept through `accept`.
  auto roots = [&](double A, double B, double C, auto&& accept) {
    if (A <= 0) return;
    const double disc = B * B - A * C;
    if (disc < 0) return;
    const double s = std::sqrt(disc);
    accept((-B - s) / A), accept((-B + s) / A);
  };
  const double r2 = c.r * c.r;
  if (c.type == mjGEOM_SPHERE) {
    roots(d.dot(d), o.dot(d), o.dot(o) - r2, [&](double t) { keep(t, 0); });
    return best;
  }
  // The side: x² + y² = r² within |z| <= h.
  roots(d.x() * d.x() + d.y() * d.y(), o.x() * d.x() + o.y() * d.y(), o.x() * o.x() + o.y() * o.y() - r2,
        [&](double t) {
          if (std::abs(o.z() + t * d.z()) <= c.h) keep(t, 0);
        });
  if (c.type == mjGEOM_CAPSULE) {  // the two half spheres beyond ±h
    for (const double zc : {c.h, -c.h}) {
      const Vec3 oc(o.x(), o.y(), o.z() - zc);
      roots(d.dot(d), oc.dot(d), oc.dot(oc) - r2, [&](double t) {
        const double z = o.z() + t * d.z();
        if (zc > 0 ? z >= c.h : z <= -c.h) keep(t, 0);
      });
    }
  } else if (d.z() != 0) {  // a cylinder's caps
    for (const double zc : {c.h, -c.h}) {
      const double t = (zc - o.z()) / d.z();
      const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
      if (x * x + y * y <= r2) keep(t, 1);
    }
  }
  return best;
}

Vec3 Rasterizer::curved_normal(const Curved& c, double a, double b, double t, int part) noexcept {
  const Vec3 d = c.d0 * a + c.d1 * b + c.d2;
  const Vec3 p = c.o + t * d;
  Vec3 nl;
  if (c.type == mjGEOM_SPHERE)
    nl = p;
  else if (c.type == mjGEOM_CAPSULE)
    nl = p - Vec3(0, 0, std::clamp(p.z(), -c.h, c.h));
  else
    nl = part == 1 ? Vec3(0, 0, p.z() >= 0 ? 1.0 : -1.0) : Vec3(p.x(), p.y(), 0);
  Vec3 n = c.M * nl;
  const double len = n.norm();
  const Vec3 ray(a, b, 1.0);
  n = len > 0 ? Vec3(n / len) : Vec3(-ray.normalized());
  if (n.dot(ray) > 0) n = -n;  // the side facing the camera
  return n;
}

Result<std::unique_ptr<CameraRenderer>> make_camera(const mjModel* model, const SceneAppearance* appearance,
                                                    const CameraIntrinsics& intrinsics, const RenderOptions& options,
                                                    io::CameraRendering renderer) {
  if (renderer == io::CameraRendering::kRayCast) {
    auto c = RayCaster::create(model, appearance, intrinsics, options);
    if (!c) return c.error();
    return std::unique_ptr<CameraRenderer>(std::make_unique<RayCaster>(std::move(*c)));
  }
  auto c = Rasterizer::create(model, appearance, intrinsics, options);
  if (!c) return c.error();
  return std::unique_ptr<CameraRenderer>(std::make_unique<Rasterizer>(std::move(*c)));
}

}  // namespace cellmate::sim
