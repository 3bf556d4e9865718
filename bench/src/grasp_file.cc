#include "graspflow/bench/grasp_file.h"

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/provenance.h"
#include "graspflow/core/version.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/sim/world.h"

namespace graspflow::bench {

void write_grasp_file(const std::filesystem::path& path, const GraspFile& g) {
  if (!g.scores.empty() && g.scores.size() != g.X_OG.size())
    fail(path.string(), "{} scores for {} grasps", g.scores.size(), g.X_OG.size());
  AtomicOutput out(path);
  {
    h5::File file = h5::File::create(out.temp_path());
    const h5::Location root = file.root();
    objects::write_grasp_poses(root, g.X_OG);
    if (!g.scores.empty()) h5::write<double>(root, "scores", g.scores, {g.scores.size()});
    h5::stamp_schema(root, kGraspSchema);
    h5::set_attr(root, "object", g.object);
    h5::set_attr(root, "sampler", g.sampler);
    if (!g.cloud_from.empty()) h5::set_attr(root, "cloud_from", g.cloud_from);
    h5::set_attr(root, "seed", static_cast<std::int64_t>(g.seed));
    h5::set_attr(root, "config", g.config_yaml);
    write_version_attributes(root);
    file.close();
  }
  out.commit();
}

GraspFile read_grasp_file(const std::filesystem::path& path) {
  const h5::File file = h5::File::open_read(path);
  const h5::Location root = file.root();
  h5::require_schema(root, kGraspSchema);
  GraspFile g;
  g.X_OG = objects::read_grasp_poses(root, "transforms");
  if (h5::exists(root, "scores")) {
    g.scores = h5::read<double>(root, "scores");
    if (g.scores.size() != g.X_OG.size())
      fail(path.string(), "'scores' has {} rows for {} grasps", g.scores.size(), g.X_OG.size());
  }
  g.object = h5::attr_string(root, "object");
  g.sampler = h5::attr_string(root, "sampler");
  if (h5::has_attr(root, "cloud_from")) g.cloud_from = h5::attr_string(root, "cloud_from");
  g.config_yaml = h5::attr_string(root, "config");
  g.seed = static_cast<std::uint64_t>(h5::attr_int(root, "seed"));
  return g;
}

}  // namespace graspflow::bench
