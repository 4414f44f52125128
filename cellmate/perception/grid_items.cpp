// cellmate/perception/grid_items.cpp — see grid_items.hpp.
#include "cellmate/perception/grid_items.hpp"

#include <algorithm>
#include <cmath>

namespace cellmate::perception {

GridItemsFinder::GridItemsFinder(int rows, int cols, double resolution_m, const GridItemsParams& params)
    : rows_(rows), cols_(cols), res_(resolution_m), p_(params) {
  const bool ok = rows > 0 && cols > 0 && resolution_m > 0 && std::isfinite(resolution_m) &&
                  params.item_diameter_m > 0 && std::isfinite(params.item_diameter_m);
  if (!ok) {
    rows_ = cols_ = 0;
    return;
  }
  unexplained_.assign(std::size_t(rows) * std::size_t(cols), 0);
  const double rc = 0.5 * params.item_diameter_m / resolution_m;  // radius in cells
  const int R = int(std::ceil(rc));
  for (int dr = -R; dr <= R; ++dr)
    for (int dc = -R; dc <= R; ++dc)
      if (double(dr * dr + dc * dc) <= rc * rc + 1e-9) disc_.emplace_back(dr, dc);
}

int GridItemsFinder::find(std::span<const float> og, std::span<const Vec2> detected, std::span<Vec2> out,
                          int& out_count) noexcept {
  if (rows_ == 0 || og.size() != unexplained_.size() || out_count < 0) return 0;
  const double r = 0.5 * p_.item_diameter_m, reach = r + p_.explained_margin_m;
  int left = 0;
  for (int row = 0; row < rows_; ++row)
    for (int c = 0; c < cols_; ++c) {
      const std::size_t i = std::size_t(row * cols_ + c);
      const float v = og[i];
      bool u = v >= p_.occupied_threshold;  // false for NaN
      const Vec2 q((c + 0.5) * res_, (row + 0.5) * res_);
      for (const Vec2& d : detected)
        if (u && (q - d).squaredNorm() <= reach * reach) u = false;
      unexplained_[i] = u ? 1 : 0;
      left += u;
    }
  const int need = int(std::ceil(p_.min_cover_fraction * double(disc_.size())));
  int added = 0;
  while (left >= need && out_count < int(out.size()) && added < p_.max_items) {
    // The disc position covering the most unexplained cells; ties next to the first one averaged (two separate
    // items cover the same count at both centres: their mean would lie between them).
    const auto cover = [&](int row, int c) {
      int n = 0;
      for (const auto& [dr, dc] : disc_) {
        const int rr = row + dr, cc = c + dc;
        if (rr >= 0 && cc >= 0 && rr < rows_ && cc < cols_) n += unexplained_[std::size_t(rr * cols_ + cc)];
      }
      return n;
    };
    int best = -1, best_row = 0, best_col = 0;
    for (int row = 0; row < rows_; ++row)
      for (int c = 0; c < cols_; ++c)
        if (const int n = cover(row, c); n > best) best = n, best_row = row, best_col = c;
    int ties = 0;
    Vec2 sum = Vec2::Zero();
    for (int row = std::max(0, best_row - 2); row <= std::min(rows_ - 1, best_row + 2); ++row)
      for (int c = std::max(0, best_col - 2); c <= std::min(cols_ - 1, best_col + 2); ++c)
        if (cover(row, c) == best) ++ties, sum += Vec2((c + 0.5) * res_, (row + 0.5) * res_);
    if (best < need || ties == 0) break;
    const Vec2 centre = sum / double(ties);
    out[std::size_t(out_count++)] = centre;
    ++added;
    // Its cells are explained now (the same reach as for a detected item).
    for (int row = 0; row < rows_; ++row)
      for (int c = 0; c < cols_; ++c) {
        const std::size_t i = std::size_t(row * cols_ + c);
        if (unexplained_[i] && (Vec2((c + 0.5) * res_, (row + 0.5) * res_) - centre).squaredNorm() <= reach * reach)
          unexplained_[i] = 0, --left;
      }
  }
  return added;
}

}  // namespace cellmate::perception
