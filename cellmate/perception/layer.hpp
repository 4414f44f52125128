// cellmate/perception/layer.hpp — is the box's content a flat surface (a new layer: a sheet laid over a full layer
// of items)? Seed 000 §3.5 / issue 5: "when no free subgrid is left the robot holds, and resumes by itself when
// space appears (an item removed, a new layer)". The paper does not say how a layer is seen; cellmate samples the
// depth image over the box floor on a lattice and calls the content a layer when nearly every sample lies on one
// height. A full layer of round items is not one: between four circles ~21% of the floor shows.
//
// Frame B as in occupancy_grid.hpp (the inner bottom corner of the box — or of the current layer — z up).
// Real time: no allocation (at most 16 × 16 samples on the stack).
#pragma once

#include "cellmate/perception/depth.hpp"

namespace cellmate::perception {

struct SurfaceParams {
  int nx = 6, ny = 5;  ///< lattice points along the box's length and width (each 1…16)
  /// Lattice kept this far from the inner walls: their faces and shadows (the near wall 6 cm above a layer hides
  /// ~2 cm of it from a camera 0.3 m beside it; at 2 cm one lattice row of six read the wall).
  double inset_m = 0.03;
  double probe_height_m = 0.05;  ///< height in B at which a lattice point is projected into the image
  double tolerance_m = 0.004;    ///< a sample within this of the median height is on the surface
  double min_fraction = 0.9;     ///< of the valid samples on the surface: flat
  int window = 1;                ///< median window radius of each depth read (pixels)
};

struct SurfaceEstimate {
  bool flat = false;
  double height_m = 0.0;  ///< median height of the valid samples in B
  double fraction = 0.0;  ///< of the valid samples within tolerance of it
  int samples = 0;        ///< valid samples
};

/// nullptr when usable, otherwise why not (static text).
const char* validate(const SurfaceParams& p) noexcept;

/// The heights in B of the surfaces the lattice points over the floor (length_m × width_m) look at: each point at
/// probe height is projected into the depth image, the depth there is read and back-projected. Fewer than half the
/// lattice valid: not flat. Invalid params or camera: not flat, 0 samples.
SurfaceEstimate estimate_surface(const DepthSpan& depth, const PinholeCamera& camera, const Iso3& world_T_floor,
                                 double length_m, double width_m, const SurfaceParams& params) noexcept;

}  // namespace cellmate::perception
