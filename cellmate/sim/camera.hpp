// cellmate/sim/camera.hpp — depth, intensity (grey) and thermal cameras ray-cast over a compiled MuJoCo world.
//
// Frames and units:
//   - The camera frame is OpenCV's optical frame: x right, y down, z forward (out of the lens). A camera's pose
//     is world_T_camera. Pixel (u, v) (column, row; (0, 0) top-left) looks along the camera-frame direction
//     ((u + 0.5 − cx) / fx, (v + 0.5 − cy) / fy, 1), i.e. through the pixel's centre. So pixel edges sit at
//     integer coordinates, as in libapriltag (pass cx, cy as they are); OpenCV puts pixel centres at integers, so
//     its camera matrix for the same camera has cx − 0.5, cy − 0.5 (tests/sim/test_camera.cpp does both).
//   - Depth is metres along the optical z axis (not along the ray), 0 = invalid: no return, outside
//     [near_m, far_m], grazing incidence, or dropped at random (invalid_pixel_fraction).
//   - Grey is 0…255; thermal is °C. Every image is row-major, index = v · width + u.
//
// Why a hand-written caster instead of mj_ray per pixel: mj_ray visits every geom for every ray, measured at
// 0.16–0.40 µs per ray, i.e. 12–30 ms for one 320×240 frame (shared/notes/simulation-costs.md), while a cell
// must run ≥ 10× real time with cameras in it. RayCaster culls once per frame instead: each candidate geom's
// bounding sphere (geom_rbound around geom_xpos) is dropped when behind the camera (or, for depth-only frames,
// beyond far), otherwise projected to the pixel rectangle it can cover; only the rays of that rectangle are
// tested against the geom, after a cheap ray–sphere rejection and a "already something nearer" check (geoms are
// visited near to far). The geometry itself is MuJoCo's: mju_rayGeom for primitives, mj_rayMesh and mj_rayHfield
// for meshes and height fields, so a hit is exactly what mj_ray reports (tested to 1e-9). Planes, which cover the
// whole image, are intersected analytically with MuJoCo's rule (front face only, within ±size where size > 0).
//
// What a pixel sees: the nearest surface along its ray among the geoms that pass the same filter as mj_ray
// (geom group in the mask, not on the excluded body, alpha of rgba/material > 0) and, with a SceneAppearance,
// whose appearance is visible. Every channel sees that surface: an object closer than near_m gives invalid depth
// (a real depth camera does not see through it) and is still seen by the grey and thermal channels.
//
// Shading (grey): Lambert with one directional light plus ambient,
//   grey = 255 · clamp(ρ · (ambient + diffuse · max(0, n·l)), 0, 1),
// ρ = the geom's albedo, or texel / 255 on the +z face of a textured box (see appearance.hpp for the texture
// convention; nearest texel, optionally n×n supersampled). n is the surface normal turned towards the camera,
// computed per geom type; meshes and height fields use −ray (mj_rayMesh does not say which face was hit).
//
// Measured (bench/bench_camera.cpp, this project's 2-core build machine, shared, Release): a 320×240 depth frame of a
// 30-geom table-top cell costs 4.5–5 ms culled (≈ 2.2 ray–geom tests per pixel, the floor plane included) against
// 21–33 ms for mj_ray per pixel; depth + grey + thermal together 5.4–6.5 ms.
//
// The geoms' poses are read from mjData (geom_xpos, geom_xmat): run mj_kinematics or mj_forward first.
// No heap allocation per frame once the first frame of a given size has been rendered.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/appearance.hpp"

struct mjModel_;
struct mjData_;

namespace cellmate::sim {

/// Pinhole intrinsics, no distortion.
struct CameraIntrinsics {
  int width = 0, height = 0;              ///< pixels (> 0)
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels (fx, fy > 0)
  double near_m = 0.05, far_m = 10.0;     ///< depth range, 0 ≤ near < far
};

/// Checks sizes, focal lengths and range (finite, > 0 where needed).
Status validate(const CameraIntrinsics& k);
/// The intrinsics of a scenario camera (validated).
Result<CameraIntrinsics> intrinsics_from_spec(const io::CameraSpec& spec);
/// Square pixels and the principal point at the image centre, from the vertical field of view (rad).
Result<CameraIntrinsics> intrinsics_from_fov(int width, int height, double fov_y_rad, double near_m = 0.05,
                                             double far_m = 10.0);

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> pixels;  ///< row-major
  T at(int u, int v) const noexcept { return pixels[std::size_t(v) * std::size_t(width) + std::size_t(u)]; }
};
using DepthImage = Image<float>;        ///< m along optical z, 0 = invalid
using GreyImage = Image<std::uint8_t>;  ///< 0…255
using ThermalImage = Image<float>;      ///< °C
using GeomIdImage = Image<int>;         ///< MuJoCo geom id of the nearest hit, −1 for none

/// Directional light for the grey channel.
struct Light {
  /// Unit-free direction pointing from the surface towards the light. Default: from behind the camera and
  /// slightly above it (camera frame: −z is behind, −y is up).
  Vec3 towards_light{0.0, -0.5, -1.0};
  bool in_camera_frame = true;  ///< false: towards_light is in the world frame
  double ambient = 0.3;         ///< ambient term (fraction of full scale)
  double diffuse = 0.7;         ///< diffuse term weight
};

struct RenderOptions {
  int exclude_body = -1;             ///< MuJoCo body id whose geoms are not seen (e.g. the camera's own link)
  std::uint32_t geom_groups = 0x3F;  ///< bit g set: geoms of group g (0…5) are seen
  bool cull = true;                  ///< false: every ray against every geom (the reference for tests)
  Light light;
  double background_grey = 40.0;  ///< grey level of rays that hit nothing (0…255)
  /// Depth pixels whose ray meets the surface at |cos(incidence)| below this read 0 (real sensors lose the
  /// return at grazing angles); 0 disables.
  double grazing_cos = 0.05;
  /// Grey channel rays per pixel along each axis (1 = one ray through the centre; 2–4 anti-alias edges, which
  /// helps sub-pixel corner refinement of markers). Depth, thermal and geom ids always use one centre ray.
  int grey_supersample = 1;
};

/// Additive noise per channel (in the channel's unit: m, grey levels, °C) and depth dropout.
struct CameraNoise {
  io::NoiseModel depth;
  io::NoiseModel grey;
  io::NoiseModel thermal;
  double invalid_pixel_fraction = 0.0;  ///< [0, 1): depth pixels set to 0 at random
};

/// A scenario sensor's noise for its channel (depth, intensity → grey, thermal) and the camera's dropout fraction.
CameraNoise camera_noise_from_spec(const io::SensorSpec& sensor);

/// Which images one render() fills; null members are not computed. Images are resized to the intrinsics.
struct FrameOutputs {
  DepthImage* depth = nullptr;
  GreyImage* grey = nullptr;
  ThermalImage* thermal = nullptr;
  GeomIdImage* geom_id = nullptr;
  /// The grey and thermal channels' own noise streams, when one render serves two cameras at one pose (an RGB-D
  /// sensor's depth and image, simulation.hpp); null: render()'s `rng`, after the depth channel's draws.
  Rng* grey_rng = nullptr;
  Rng* thermal_rng = nullptr;
};

/// What every camera renderer shares: the contract (create, render, intrinsics, options) and everything after
/// visibility — the grazing test, Lambert shading, box +z textures, noise in a fixed order (depth, dropout, grey,
/// thermal) and the thermal and geom-id channels — so that RayCaster and Rasterizer (raster.hpp) differ only in
/// how they find the nearest surface per pixel. Holds the per-frame scratch buffers (not thread-safe; one per
/// camera). The model and the appearance must outlive it.
class CameraRenderer {
 public:
  virtual ~CameraRenderer() = default;

  /// Renders one frame from one visibility pass. `noise` and `rng` may be null (no noise); with both, noise is
  /// drawn from `rng` in a fixed order, so the same seed gives the same images. Fails on a non-finite pose.
  Status render(const mjData_* data, const Iso3& world_T_camera, const FrameOutputs& out,
                const CameraNoise* noise = nullptr, Rng* rng = nullptr);

  const CameraIntrinsics& intrinsics() const noexcept { return k_; }
  const RenderOptions& options() const noexcept { return opt_; }
  RenderOptions& options() noexcept { return opt_; }

  /// The last frame's noise-free nearest-hit depth per pixel (m along optical z, before range, grazing and noise
  /// filters; +inf where nothing was hit). For tests and for consumers that need double precision. In depth-only
  /// frames, geoms wholly beyond far_m are not tested (+inf where only they would be hit).
  std::span<const double> raw_depth() const noexcept { return main_.t; }

 protected:
  /// The nearest surface per pixel of one grid (the image, or the supersampled grey grid) and its ray slopes.
  struct Hits {
    std::vector<double> t;       // m along optical z (the ray parameter of (a, b, 1)), +inf for none
    std::vector<int> id;         // geom id, −1 for none
    std::vector<double> ax, by;  // ray slopes (u + 0.5 − cx) / fx per column, (v + 0.5 − cy) / fy per row
  };
  CameraRenderer() = default;
  CameraRenderer(const CameraRenderer&) = default;
  CameraRenderer(CameraRenderer&&) noexcept = default;
  CameraRenderer& operator=(const CameraRenderer&) = default;
  CameraRenderer& operator=(CameraRenderer&&) noexcept = default;

  /// Validates the arguments of create() (`who` prefixes the messages) and stores them.
  Status init(const char* who, const mjModel_* model, const SceneAppearance* appearance,
              const CameraIntrinsics& intrinsics, const RenderOptions& options);
  /// Fills h.t and h.id for grid `grid` (0: the image, 1: the supersampled grey grid) of intrinsics `k`; h.ax and
  /// h.by are already set. depth_only: only the depth image is wanted (geoms wholly beyond far may be skipped).
  virtual void visibility(const mjData_* data, const CameraIntrinsics& k, int grid, bool depth_only, Hits& h) = 0;
  /// Per pixel of grid `grid`: |cos incidence| into cos (if not null) and the noise-free shading 0…1 into lit (if
  /// not null; background where nothing was hit). Pixels outside [near, far] may be skipped when lit is null.
  /// The default evaluates surface() per pixel.
  virtual void shade(const mjData_* data, const CameraIntrinsics& k, int grid, const Hits& h, float* cos, float* lit);
  /// One pixel of shade(): surface() of geom g hit at world ray `dir` · t, its |cos incidence| into *cos and its
  /// shading into *lit (each if not null).
  void shade_pixel(const mjData_* data, int g, const Vec3& dir, double t, float* cos, float* lit) const;
  /// Normal (world, towards the camera) and, if rho is not null, reflectance of geom `g` hit at ray `dir` · t.
  void surface(const mjData_* data, int g, const Vec3& dir, double t, Vec3& normal, double* rho) const;
  /// Lambert shading of reflectance rho with unit normal n (world) under this frame's light.
  double lit(double rho, const Vec3& n) const {
    return rho * (opt_.light.ambient + opt_.light.diffuse * std::max(0.0, n.dot(light_)));
  }
  /// The same filter as mj_ray plus the appearance's visibility.
  bool seen(int g) const;
  /// geom_xmat of geom g (row-major in mjData) as world_R_geom.
  static Mat3 world_R_geom(const mjData_* data, int g);
  /// MuJoCo's own ray test (mju_rayGeom, mj_rayMesh, mj_rayHfield) of geom g from the camera along world `dir`:
  /// the ray parameter of the hit, −1 for none.
  double ray(const mjData_* data, int g, const Vec3& dir) const;

  const mjModel_* m_ = nullptr;
  const SceneAppearance* app_ = nullptr;
  CameraIntrinsics k_;
  RenderOptions opt_;
  // Per-frame state and scratch (sized on first use).
  Vec3 cam_p_ = Vec3::Zero();
  Mat3 cam_r_ = Mat3::Identity();
  Vec3 light_ = Vec3::UnitZ();  // unit, world frame, towards the light
  Hits main_, ss_;
  std::vector<float> cos_;     // |cos incidence| per pixel (grazing test)
  std::vector<float> lit_;     // noise-free single-ray shading, 0…1
  std::vector<float> ss_lit_;  // supersampled grey grid's shading
  std::vector<float> noise_;   // one channel's additive noise per pixel
};

/// One camera over one compiled model, by culled ray casting (the reference for Rasterizer).
class RayCaster final : public CameraRenderer {
 public:
  /// `appearance` may be null (every geom albedo 0.5, 22 °C, untextured); otherwise it must have one entry per
  /// geom and valid texture indices. Fails on bad intrinsics or options.
  static Result<RayCaster> create(const mjModel_* model, const SceneAppearance* appearance,
                                  const CameraIntrinsics& intrinsics, const RenderOptions& options = {});

  /// How many ray–geom tests the last frame ran (culling statistics).
  std::int64_t last_ray_tests() const noexcept { return ray_tests_; }

 private:
  RayCaster() = default;
  struct Candidate {
    int geom;
    double zmin;  // lower bound of the geom's depth along z (m)
    int u0, u1, v0, v1;
  };
  void visibility(const mjData_* data, const CameraIntrinsics& k, int grid, bool depth_only, Hits& h) override;
  // Analytic plane test over the whole image; returns the number of rays tested.
  std::int64_t plane(const mjData_* data, int g, const CameraIntrinsics& k, Hits& h) const;

  std::vector<Candidate> cand_;
  std::int64_t ray_tests_ = 0;
};

/// The peer: depth by one mj_ray call per pixel (same filter, same ray directions, no culling), for the
/// benchmark and the culling tests. `depth` is resized; `raw` (optional) gets the hit depth, +inf for none.
Status depth_by_mj_ray(const mjModel_* model, const mjData_* data, const CameraIntrinsics& k,
                       const Iso3& world_T_camera, const RenderOptions& options, DepthImage& depth,
                       std::vector<double>* raw = nullptr);

}  // namespace cellmate::sim
