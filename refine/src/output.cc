#include "graspflow/refine/output.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/provenance.h"
#include "graspflow/core/version.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/refine/execution.h"

namespace graspflow::refine {

namespace {

std::vector<std::uint8_t> reachability(const ExecutionClassifier& c, std::span<const Pose> X,
                                       const Scene& scene, int threads) {
  std::vector<std::uint8_t> r(X.size());
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, X.size(),
                      [&](std::size_t i) { r[i] = c.reachable(X[i], scene) ? 1 : 0; });
  });
  return r;
}

}  // namespace

RefineReport refine_with_report(std::span<const Pose> X_OG,
                                std::span<const ClassifierPtr> classifiers, const Scene& scene,
                                const RefineOptions& options, const RefineConfig& config) {
  check_grasps(X_OG);
  RefineReport rep;
  rep.initial.assign(X_OG.begin(), X_OG.end());
  rep.method = method_name(options.method);
  rep.seed = options.seed;
  rep.threads = options.threads;
  rep.iterations_requested = options.iterations;
  rep.config_yaml = config_to_yaml(config);
  for (const auto& c : classifiers) rep.classifier_names.push_back(c ? c->name() : "?");
  const ExecutionClassifier* execution = nullptr;
  for (const auto& c : classifiers)
    if (auto* e = dynamic_cast<const ExecutionClassifier*>(c.get())) execution = e;
  if (execution) {
    rep.reachable_initial = reachability(*execution, X_OG, scene, std::max(1, options.threads));
    std::size_t reachable = 0;
    for (auto v : *rep.reachable_initial) reachable += v;
    if (reachable == 0) {
      const Vec3 p = scene.X_OB.inverse().translation();
      rep.warnings.push_back(fmt::format(
          "all {} initial grasps are unreachable by the arm with the object frame at ({:.3f}, "
          "{:.3f}, {:.3f}) m in the robot base frame (execution.object_position_in_base_m): the "
          "execution classifier gives only its unreachability penalty",
          X_OG.size(), p.x(), p.y(), p.z()));
    }
  }
  rep.result = refine(X_OG, classifiers, scene, options);
  if (execution)
    rep.reachable_final =
        reachability(*execution, rep.result.X_OG, scene, std::max(1, options.threads));
  return rep;
}

void write_refine_file(const std::filesystem::path& path, const RefineReport& rep) {
  const RefineResult& r = rep.result;
  const hsize_t n = r.n, k = r.k, cols = static_cast<hsize_t>(r.iterations + 1);
  if (rep.initial.size() != r.n || rep.classifier_names.size() != r.k ||
      r.initial_logits.size() != r.n * r.k || r.logits.size() != r.n * r.k)
    fail(path.string(),
         "inconsistent refine report: {} initial grasps, {} classifier names, {} initial logits "
         "and {} final logits for {} grasps x {} classifiers",
         rep.initial.size(), rep.classifier_names.size(), r.initial_logits.size(), r.logits.size(),
         r.n, r.k);
  AtomicOutput out(path);
  {
    h5::File f = h5::File::create(out.temp_path());
    const h5::Location root = f.root();
    objects::write_grasp_poses(root, r.X_OG, "transforms");
    objects::write_grasp_poses(root, rep.initial, "initial_transforms");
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
    h5::stamp_schema(root, kRefineSchema);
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
    write_version_attributes(root);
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
  h5::require_schema(root, kRefineSchema);
  ComputeUsed u;
  u.value_evaluations = h5::attr_int(root, "value_evaluations");
  u.gradient_evaluations = h5::attr_int(root, "gradient_evaluations");
  u.wall_s = h5::attr_double(root, "wall_time_s");
  return u;
}

}  // namespace graspflow::refine
