// cellmate/perception/layer.cpp — see layer.hpp.
#include "cellmate/perception/layer.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace cellmate::perception {

const char* validate(const SurfaceParams& p) noexcept {
  if (p.nx < 1 || p.nx > 16 || p.ny < 1 || p.ny > 16) return "lattice must be 1…16 points a side";
  if (!(p.inset_m >= 0 && std::isfinite(p.inset_m))) return "inset_m must be finite and >= 0";
  if (!std::isfinite(p.probe_height_m)) return "probe_height_m must be finite";
  if (!(p.tolerance_m > 0 && std::isfinite(p.tolerance_m))) return "tolerance_m must be finite and > 0";
  if (!(p.min_fraction > 0 && p.min_fraction <= 1)) return "min_fraction must be in (0, 1]";
  if (p.window < 0 || p.window > 7) return "window must be in [0, 7]";
  return nullptr;
}

SurfaceEstimate estimate_surface(const DepthSpan& depth, const PinholeCamera& camera, const Iso3& world_T_floor,
                                 double length_m, double width_m, const SurfaceParams& p) noexcept {
  SurfaceEstimate out;
  if (validate(p) != nullptr || depth.empty() || !camera.valid() || depth.width != camera.width ||
      depth.height != camera.height || !(length_m > 2 * p.inset_m) || !(width_m > 2 * p.inset_m) ||
      !world_T_floor.matrix().allFinite())
    return out;
  std::array<double, 256> h{};
  int n = 0;
  const Iso3 floor_T_world = world_T_floor.inverse(Eigen::Isometry);
  for (int i = 0; i < p.nx; ++i)
    for (int j = 0; j < p.ny; ++j) {
      const double x = p.inset_m + (length_m - 2 * p.inset_m) * (p.nx == 1 ? 0.5 : double(i) / (p.nx - 1));
      const double y = p.inset_m + (width_m - 2 * p.inset_m) * (p.ny == 1 ? 0.5 : double(j) / (p.ny - 1));
      double u = 0, v = 0;
      if (!camera.project(world_T_floor * Vec3(x, y, p.probe_height_m), u, v)) continue;
      const int ui = int(std::floor(u)), vi = int(std::floor(v));
      if (ui < 0 || vi < 0 || ui >= depth.width || vi >= depth.height) continue;
      const float z = window_median_depth(depth, ui, vi, p.window);
      if (!valid_depth(z)) continue;
      h[std::size_t(n++)] = (floor_T_world * camera.world_point_of_pixel(ui, vi, double(z))).z();
    }
  out.samples = n;
  if (n == 0 || 2 * n < p.nx * p.ny) return out;
  std::nth_element(h.begin(), h.begin() + n / 2, h.begin() + n);
  out.height_m = h[std::size_t(n / 2)];
  int on = 0;
  for (int k = 0; k < n; ++k) on += std::abs(h[std::size_t(k)] - out.height_m) <= p.tolerance_m ? 1 : 0;
  out.fraction = double(on) / double(n);
  out.flat = out.fraction >= p.min_fraction;
  return out;
}

}  // namespace cellmate::perception
