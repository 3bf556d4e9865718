// Grasp candidates for labeling, in the grasp frame (grasp_frame.h), drawn in groups of `rolls`:
//   antipodal  ACRONYM's geometric sampler: a surface point and its normal, a ray along -normal,
//              the farthest hit as the opposite contact, pairs at most max_width_m apart; x
//              along the contact axis, the contact midpoint at z = 0.100 m, and `rolls`
//              approach directions about the closing axis (every 360/rolls degrees);
//   uniform    the paper's second source: closing-region centres uniform in the object's
//              bounding box grown by a margin, rotations uniform on SO(3).
// Candidate i of an object depends only on (seed, object index, i), whatever the threads.
#pragma once

#include <cstdint>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/enum_names.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/object.h"

namespace graspflow::sim {

enum class CandidateSource : std::int8_t { kAntipodal = 0, kUniform = 1, kGiven = 2 };
// The names of CandidateSource (a shard's attribute source_names; "unknown" outside it).
inline constexpr auto kCandidateSourceNames =
    enum_names<CandidateSource>({{CandidateSource::kAntipodal, "antipodal"},
                                 {CandidateSource::kUniform, "uniform"},
                                 {CandidateSource::kGiven, "given"}});
static_assert(kCandidateSourceNames.dense() && kCandidateSourceNames.unique());
inline const char* candidate_source_name(CandidateSource source) {
  return kCandidateSourceNames.name(source);
}

struct CandidateConfig {
  double antipodal_fraction = 0.5;  // share of groups from the antipodal sampler
  int rolls = 12;                   // candidates per group
  double max_width_m = 0.08;        // widest antipodal pair
  double uniform_margin_m = 0.02;   // growth of the bounding box for uniform candidates
  int max_attempts = 200;           // surface draws per antipodal group before giving up

  template <class V>
  void visit(V& v) {
    v("antipodal_fraction", antipodal_fraction, unit_interval());
    v("rolls", rolls, in_range(1, 360));
    v("max_width_m", max_width_m, positive());
    v("uniform_margin_m", uniform_margin_m, non_negative());
    v("max_attempts", max_attempts, in_range(1, 100000));
  }
};

struct Candidate {
  Pose X_OG;
  CandidateSource source;
};

// Area-weighted samples of the object's outer surface (faces shared by touching parts are
// excluded). Built once per object, read-only after.
class SurfaceSampler {
 public:
  explicit SurfaceSampler(const objects::ObjectModel& object);
  // A point on the outer surface and its outward normal.
  void sample(Rng& rng, Vec3& point, Vec3& normal) const;
  const objects::TriangleMesh& surface() const { return surface_; }

 private:
  const objects::ObjectModel& object_;
  objects::TriangleMesh surface_;
  std::vector<int> triangle_part_;
  std::vector<double> cumulative_area_;
};

class CandidateGenerator {
 public:
  CandidateGenerator(const objects::ObjectModel& object, const CandidateConfig& config);
  // Candidate `index` of the object with index `object_index` in the run.
  Candidate candidate(std::uint64_t seed, std::uint64_t object_index, std::uint64_t index) const;

 private:
  const objects::ObjectModel& object_;
  CandidateConfig config_;
  SurfaceSampler surface_;
};

}  // namespace graspflow::sim
