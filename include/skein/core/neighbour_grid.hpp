// Which points lie near each other, in O(n) instead of comparing every pair: a hashed 2-D grid
// of square cells `cell` wide over x, y, rebuilt each call by a counting sort into arrays sized
// once. The candidates of a point are the points in the 3 x 3 cells around it: every point within
// `cell` of it is among them (in 3-D too, as a 3-D distance is at least the x-y one); a hash
// collision adds far points, never drops a near one. The supervisor's separation rule uses it
// (1000 drones: ~1000 x 9 cells instead of 10^6 pairs per tick).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "skein/core/geometry.hpp"

namespace skein::core {

class NeighbourGrid {
 public:
  /// Sizes the arrays for up to `capacity` points. Not control-loop safe (allocates).
  explicit NeighbourGrid(std::size_t capacity = 0) {
    std::size_t h = 16;
    while (h < 2 * capacity) h *= 2;
    mask_ = h - 1;
    start_.assign(h + 1, 0);
    fill_.assign(h, 0);
    items_.assign(capacity, 0);
    key_of_.assign(capacity, 0);
  }

  /// Files points 0..n-1 (n <= capacity) with keep(i) true and a finite pos(i) into cells `cell`
  /// (> 0) wide. Control-loop safe (no allocation).
  template <class Pos, class Keep>
  void build(std::size_t n, double cell, Pos pos, Keep keep) noexcept {
    cell_ = cell;
    n = std::min(n, items_.size());
    std::fill(start_.begin(), start_.end(), 0u);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& p = pos(i);
      const bool in = keep(i) && std::isfinite(p.x()) && std::isfinite(p.y());
      key_of_[i] = in ? static_cast<std::uint32_t>(key(coord(p.x()), coord(p.y()))) : kOut;
      if (in) ++start_[key_of_[i] + 1];
    }
    for (std::size_t k = 1; k < start_.size(); ++k) start_[k] += start_[k - 1];
    std::copy(start_.begin(), start_.end() - 1, fill_.begin());
    for (std::size_t i = 0; i < n; ++i)
      if (key_of_[i] != kOut) items_[fill_[key_of_[i]]++] = static_cast<std::uint32_t>(i);
  }

  /// Calls visit(j) once for each filed point j in the 3 x 3 cells around p (p itself, if filed,
  /// among them). Control-loop safe.
  template <class Visit>
  void near(const Vec3& p, Visit visit) const noexcept {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return;
    const std::int64_t cx = coord(p.x()), cy = coord(p.y());
    std::size_t seen[9];
    std::size_t n_seen = 0;
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const std::size_t k = key(cx + dx, cy + dy);
        bool dup = false;
        for (std::size_t s = 0; s < n_seen; ++s) dup = dup || seen[s] == k;
        if (dup) continue;  // two of the nine cells in one bucket: visit it once
        seen[n_seen++] = k;
        for (std::uint32_t q = start_[k]; q < start_[k + 1]; ++q) visit(items_[q]);
      }
    }
  }

 private:
  static constexpr std::uint32_t kOut = 0xffffffffu;
  std::int64_t coord(double v) const noexcept {
    const double c = std::floor(v / cell_);
    return static_cast<std::int64_t>(c < -1e15 ? -1e15 : (c > 1e15 ? 1e15 : c));
  }
  std::size_t key(std::int64_t cx, std::int64_t cy) const noexcept {
    const auto h =
        static_cast<std::uint64_t>(cx) * 73856093u ^ static_cast<std::uint64_t>(cy) * 19349663u;
    return static_cast<std::size_t>((h ^ (h >> 29)) & mask_);
  }

  double cell_ = 1.0;
  std::size_t mask_ = 15;
  std::vector<std::uint32_t> start_, fill_, items_, key_of_;
};

}  // namespace skein::core
