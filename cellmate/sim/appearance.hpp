// cellmate/sim/appearance.hpp — what the simulated cameras see of each MuJoCo geom: grey level, temperature and
// an optional printed texture (a fiducial marker). The world builder fills it from the scenario; the cameras
// (cellmate/sim/camera.hpp) read it. Kept apart from mjModel because MuJoCo has no notion of temperature, and
// because textures for ray casting are looked up in geom-local coordinates, not through MuJoCo's materials.
#pragma once

#include <cstdint>
#include <vector>

namespace cellmate::sim {

/// A greyscale image printed on the +z face of a box geom: u runs along the geom's local +x, v along local −y
/// (so the image reads upright when the face is seen from above with x to the right), each from −half-size to
/// +half-size of the face. pixel(0, 0) is the top-left (u = −sx, v-row 0 at local y = +sy).
struct Texture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  ///< row-major, width × height, 0 = black, 255 = white
  std::uint8_t at(int col, int row) const noexcept { return pixels[std::size_t(row) * std::size_t(width) + col]; }
};

struct GeomAppearance {
  float albedo = 0.5f;          ///< diffuse reflectance in [0, 1] (intensity camera)
  float temperature_C = 22.0f;  ///< surface temperature (thermal camera), °C
  int texture = -1;             ///< index into SceneAppearance::textures, on the geom's +z face; −1 for none
  bool visible = true;          ///< false: cameras look through it (e.g. collision-only helper geoms)
};

/// Per-geom appearance of a compiled world, indexed by MuJoCo geom id (size == mjModel::ngeom).
struct SceneAppearance {
  std::vector<GeomAppearance> geoms;
  std::vector<Texture> textures;
  float ambient_temperature_C = 22.0f;  ///< what a thermal pixel that hits nothing reads
};

}  // namespace cellmate::sim
