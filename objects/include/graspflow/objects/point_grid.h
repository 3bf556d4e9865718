// A uniform hash grid over a point set for radius queries (normals, neighbourhoods). Read-only
// after construction, so it may be shared between threads.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "graspflow/core/pose.h"

namespace graspflow::objects {

class PointGrid {
 public:
  PointGrid(std::span<const Vec3> points, double cell_m) : points_(points), cell_(cell_m) {
    for (std::size_t i = 0; i < points.size(); ++i) cells_[key(cell_of(points[i]))].push_back(i);
  }

  // Indices of the points within radius_m of p, in increasing index order.
  std::vector<std::size_t> within(const Vec3& p, double radius_m) const {
    std::vector<std::size_t> out;
    const Eigen::Vector3i lo = cell_of(p - Vec3::Constant(radius_m));
    const Eigen::Vector3i hi = cell_of(p + Vec3::Constant(radius_m));
    const double r2 = radius_m * radius_m;
    for (int x = lo.x(); x <= hi.x(); ++x)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int z = lo.z(); z <= hi.z(); ++z) {
          auto it = cells_.find(key({x, y, z}));
          if (it == cells_.end()) continue;
          for (std::size_t i : it->second)
            if ((points_[i] - p).squaredNorm() <= r2) out.push_back(i);
        }
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  Eigen::Vector3i cell_of(const Vec3& p) const {
    return {static_cast<int>(std::floor(p.x() / cell_)),
            static_cast<int>(std::floor(p.y() / cell_)),
            static_cast<int>(std::floor(p.z() / cell_))};
  }
  static std::uint64_t key(const Eigen::Vector3i& c) {
    auto u = [](int v) {
      return static_cast<std::uint64_t>(static_cast<std::uint32_t>(v) & 0x1fffff);
    };
    return u(c.x()) | (u(c.y()) << 21) | (u(c.z()) << 42);
  }
  std::span<const Vec3> points_;
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells_;
};

}  // namespace graspflow::objects
