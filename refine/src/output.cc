#include "graspflow/refine/output.h"

#include <fmt/format.h>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/version.h"
#include "graspflow/sim/grasp_io.h"

namespace graspflow::refine {

void write_refine_file(const std::filesystem::path& path, const RefineReport& rep) {
  const RefineResult& r = rep.result;
  const hsize_t n = r.n, k = r.k, cols = static_cast<hsize_t>(r.iterations + 1);
  if (rep.initial.size() != r.n || rep.classifier_names.size() != r.k ||
      r.initial_logits.size() != r.n * r.k || r.logits.size() != r.n * r.k)
    fail(path.string(), "inconsistent refine report");
  AtomicOutput out(path);
  {
    h5::File f = h5::File::create(out.temp_path());
    const h5::Location root = f.root();
    sim::write_grasp_poses(root, r.X_OG, "transforms");
    sim::write_grasp_poses(root, rep.initial, "initial_transforms");
    h5::write<double>(root, "scores", r.scores, {n, cols});
    std::vector<double> final_scores(r.n);
    for (std::size_t i = 0; i < r.n; ++i) final_scores[i] = r.final_score(i);
    h5::write<double>(root, "final_scores", final_scores, {n});
    h5::write<double>(root, "final_logits", r.logits, {n, k});
    h5::write<double>(root, "initial_logits", r.initial_logits, {n, k});
    h5::write_strings(root, "classifiers", rep.classifier_names);
    h5::write<std::int32_t>(root, "accepted", r.accepted, {n});
    h5::write<std::uint8_t>(root, "frozen", r.frozen, {n});
    if (rep.reachable_initial)
      h5::write<std::uint8_t>(root, "reachable_initial", *rep.reachable_initial, {n});
    if (rep.reachable_final)
      h5::write<std::uint8_t>(root, "reachable_final", *rep.reachable_final, {n});
    h5::set_attr(root, "schema", std::string("graspflow.refine"));
    h5::set_attr(root, "schema_version", std::int64_t{1});
    h5::set_attr(root, "method", rep.method);
    h5::set_attr(root, "seed", static_cast<std::int64_t>(rep.seed));
    h5::set_attr(root, "threads", std::int64_t{rep.threads});
    h5::set_attr(root, "iterations_requested", std::int64_t{rep.iterations_requested});
    h5::set_attr(root, "iterations_run", std::int64_t{r.iterations});
    h5::set_attr(root, "stop_reason", r.stop_reason);
    h5::set_attr(root, "value_evaluations", r.used.value_evaluations);
    h5::set_attr(root, "gradient_evaluations", r.used.gradient_evaluations);
    h5::set_attr(root, "wall_time_s", r.used.wall_s);
    h5::set_attr(root, "config", rep.config_yaml);
    h5::set_attr(root, "graspflow_version", project_version());
    h5::set_attr(root, "graspflow_revision", project_revision());
    h5::set_attr(root, "versions", core_versions_summary());
    std::string warnings;
    for (const auto& w : rep.warnings) warnings += w + "\n";
    h5::set_attr(root, "warnings", warnings);
    if (rep.reachable_initial) {
      bool any = false;
      for (auto v : *rep.reachable_initial) any = any || v;
      h5::set_attr(root, "all_unreachable_initial", std::int64_t{any ? 0 : 1});
    }
    f.close();
  }
  out.commit();
}

ComputeUsed read_compute_used(const std::filesystem::path& path) {
  const h5::File f = h5::File::open_read(path);
  const h5::Location root = f.root();
  if (!h5::has_attr(root, "schema") || h5::attr_string(root, "schema") != "graspflow.refine")
    fail(path.string(), "not a graspflow refine output (schema attribute)");
  ComputeUsed u;
  u.value_evaluations = h5::attr_int(root, "value_evaluations");
  u.gradient_evaluations = h5::attr_int(root, "gradient_evaluations");
  u.wall_s = h5::attr_double(root, "wall_time_s");
  return u;
}

}  // namespace graspflow::refine
