// Seeded random numbers. Every random draw in a data path goes through an Rng created from the
// run's seed and a stream id (object index, grasp index, ...), so results do not depend on how
// work is split across threads. Distributions are implemented here, not taken from <random>,
// because the standard leaves their algorithms to the library: the same seed must give the same
// data on every platform.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <initializer_list>
#include <random>

namespace graspflow {

class Rng {
 public:
  // Seeds from the run seed and a list of stream ids through std::seed_seq (fully specified).
  Rng(std::uint64_t seed, std::initializer_list<std::uint64_t> stream);

  std::uint64_t next_u64() { return engine_(); }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n);
  // Standard normal (Box-Muller; the spare value is cached).
  double normal();
  Eigen::Vector3d normal3() { return {normal(), normal(), normal()}; }
  // Uniformly distributed rotation (Shoemake's method).
  Eigen::Quaterniond rotation();
  // Uniform direction on the unit sphere.
  Eigen::Vector3d direction();

 private:
  std::mt19937_64 engine_;
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace graspflow
