// cellmate/sim/raster.hpp — the same cameras as RayCaster (camera.hpp: frames, units, invalid-pixel rules, noise,
// shading, textures, thermal, geom ids) found by a CPU z-buffer over MuJoCo's geoms instead of one ray per pixel.
//
// Decision (issue 19; docs/cameras.md): a hand-written CPU rasterizer, not MuJoCo's OpenGL renderer in OSMesa,
// because the images must match the ray caster per pixel (its Lambert shading, appearance.hpp's texture convention,
// the thermal and geom-id channels, the noise order), because the output must be bit-for-bit deterministic
// whatever the thread count (llvmpipe's is not promised), and because it needs no new dependency.
//
// How a frame is made (raster.cpp):
//   - create(): every seen geom is tessellated once in model-local coordinates: boxes (12 triangles), finite
//     planes (a quad), meshes (MuJoCo's mesh_vert/mesh_face), height fields (their grid, sides and base); spheres,
//     ellipsoids, capsules and cylinders as inscribed polyhedra at 8, 16, 32 and 64 segments, the level chosen per
//     frame so that the facets stay within half a pixel of the true surface. Planes with a size 0 (infinite) are
//     drawn analytically over the whole image.
//   - render(): per geom, its bounding sphere is culled against the frustum, its vertices moved to the camera
//     frame, back faces dropped for convex primitives seen from outside, triangles clipped against z = 1 µm (so that
//     objects nearer than near_m still occlude and read invalid, as the caster's do) and a guard band, snapped to
//     1/256 pixel and filled with integer edge functions (top-left rule, pixel centres at (u + 0.5, v + 0.5)) and a
//     z-test on 1/z, which is affine in the image for a planar face.
//   - The depth of a pixel is then recomputed in double from its face's plane (exact for boxes, planes, meshes),
//     and for curved primitives from one analytic ray test against the geom (mju_rayGeom, as the caster), so depth
//     and normal equal the caster's except at silhouettes. Flat untextured faces are shaded once per face.
// No heap allocation per frame once the first frame of a given size has been rendered. Single-threaded.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "cellmate/sim/camera.hpp"

namespace cellmate::sim {

class Rasterizer final : public CameraRenderer {
 public:
  /// Same contract as RayCaster::create.
  static Result<Rasterizer> create(const mjModel_* model, const SceneAppearance* appearance,
                                   const CameraIntrinsics& intrinsics, const RenderOptions& options = {});

  /// Triangles set up (after culling and clipping) in the last frame's image pass (statistics).
  std::int64_t last_triangles() const noexcept { return triangles_; }

 private:
  Rasterizer() = default;
  // Model-local triangles; a vertex is (x, y, z, s), placed at scale ⊙ (x, y, z) + s · offset (capsules' halves).
  struct Shape {
    std::vector<float> vert;       // 4 per vertex
    std::vector<int> tri;          // 3 per triangle
    std::vector<std::int8_t> tag;  // per triangle: 1 on a box's +z face (textured there), 2 on a cylinder's cap (a
                                   // plane of the true surface: no refinement), else 0
  };
  struct GeomShape {
    int lod[4] = {-1, -1, -1, -1};  // shape index per level (8, 16, 32, 64 segments); lod[0] only for flat shapes
    float scale[3] = {1, 1, 1};
    float offset_z = 0;
    float radius = 0;         // for the level of detail: the largest radius of curvature
    bool curved = false;      // depth and normal from one ray test per pixel
    bool convex = false;      // back faces may be dropped when the camera is outside
    bool facing = false;      // shaded with the normal facing the ray (meshes, height fields: as the caster)
    bool front_only = false;  // planes: seen from their +z side only
    bool analytic_plane = false;
  };
  // One rasterized face of this frame (a triangle or an analytic plane).
  struct Face {
    double n[3];  // plane n · p = nd in the camera frame (n not unit)
    double nd;
    float nc[3];  // unit normal facing the camera, camera frame (grazing test)
    float lit;    // shading of a flat untextured face
    int geom;
    int kind;     // kFlat (lit per face), kFacing (normal = −ray; lit holds ρ), kGeneral (surface() per pixel)
    bool refine;  // curved primitive: depth from one ray test per pixel
  };
  // A sphere, capsule or cylinder of this frame in its own frame: the camera at o, the ray of slopes (a, b) along
  // d0 a + d1 b + d2 (its parameter is the depth along optical z), M = camera_R_geom (normals back to the camera).
  struct Curved {
    int type = -1;  // mjGEOM_SPHERE, _CAPSULE, _CYLINDER; −1: not set this frame (MuJoCo's ray test instead)
    double r = 0, h = 0;
    Vec3 o, d0, d1, d2;
    Mat3 M;
  };
  struct Grid {
    int width = 0, height = 0;
    std::vector<float> w;        // z-buffer: 1/z, 0 = nothing
    std::vector<int> face;       // index into faces_, −1 for none
    std::vector<float> inv_len;  // 1 / |(a, b, 1)| per pixel
  };

  void visibility(const mjData_* data, const CameraIntrinsics& k, int grid, bool depth_only, Hits& h) override;
  void shade(const mjData_* data, const CameraIntrinsics& k, int grid, const Hits& h, float* cos, float* lit) override;
  void build_shapes();
  void draw_geom(const mjData_* data, const CameraIntrinsics& k, int g, bool depth_only, Grid& grid);
  void draw_plane(const mjData_* data, const CameraIntrinsics& k, int g, Grid& grid);
  int add_face(int g, const double n[3], double nd, int kind, bool refine);
  void fill_polygon(const CameraIntrinsics& k, const double (*p)[3], int nv, int face, Grid& grid);

  std::vector<Shape> shapes_;
  std::vector<GeomShape> geoms_;
  std::vector<Face> faces_;  // capacity fixed at create()
  std::size_t nfaces_ = 0;
  /// The nearest hit of curved geom c's surface at or beyond the camera along (a, b, 1) (−1 for none), its part
  /// (0 side or sphere, 1 a cylinder's cap) into *part. The same surface as mju_rayGeom, with the transforms done
  /// once per frame instead of per pixel.
  static double curved_hit(const Curved& c, double a, double b, int* part) noexcept;
  /// Unit normal (camera frame, towards the camera) of curved geom c at the hit t along (a, b, 1).
  static Vec3 curved_normal(const Curved& c, double a, double b, double t, int part) noexcept;

  std::vector<double> vc_;         // camera-frame vertices of the geom being drawn
  std::vector<Curved> curved_;     // per geom, set when drawn this frame
  std::vector<std::int8_t> part_;  // per pixel of grid 0 and 1 (refined curved hits): curved_hit's part
  Grid grid_[2];
  Vec3 light_c_ = Vec3::UnitZ();  // towards the light, camera frame
  std::int64_t triangles_ = 0;
};

/// A scenario camera's renderer: Rasterizer (the default) or RayCaster, behind the shared interface.
Result<std::unique_ptr<CameraRenderer>> make_camera(const mjModel_* model, const SceneAppearance* appearance,
                                                    const CameraIntrinsics& intrinsics, const RenderOptions& options,
                                                    io::CameraRendering renderer = io::CameraRendering::kRaster);

}  // namespace cellmate::sim
