// graspflow refine: refine a file of grasps with a GraspFlow flow or a baseline.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <thread>

#include "command_config.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/refine/execution.h"
#include "graspflow/refine/output.h"
#include "graspflow/refine/refine.h"
#include "learn_commands.h"

namespace graspflow::cli {

namespace {

struct RefineArgs {
  ObjectSource objects;
  std::string grasps, object, out, config, classifiers, method, budget_from, budget_by = "time";
  std::string stability_model, cloud;
  std::optional<int> iterations;
  std::uint64_t seed = 0;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<double> handover_point;
  std::optional<std::int64_t> max_evaluations;
  std::optional<double> max_wall_s;
};

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

void run_refine(const RefineArgs& a) {
  CommandConfig<refine::RefineConfig> given(a.config);
  if (!a.method.empty()) {
    given->method = a.method;  // the check refuses an unknown name
    given.set_by("method", "--method");
  }
  if (a.iterations) {
    given->iterations = *a.iterations;
    given.set_by("iterations", "--iterations");
  }
  if (!a.classifiers.empty()) {
    given->classifiers = split_list(a.classifiers);
    given.set_by("classifiers", "--classifiers");
  }
  if (a.max_evaluations) {
    given->budget.max_evaluations = *a.max_evaluations;
    given.set_by("budget.max_evaluations", "--max-evaluations");
  }
  if (a.max_wall_s) {
    given->budget.max_wall_s = *a.max_wall_s;
    given.set_by("budget.max_wall_s", "--max-wall-s");
  }
  const refine::RefineConfig& cfg = given.check();
  // The learned classifier runs in graspflow-learn: hand over before any output or work.
  const bool stability = std::find(cfg.classifiers.begin(), cfg.classifiers.end(), "stability") !=
                         cfg.classifiers.end();
  if (stability) ensure_libtorch("refine");

  const std::filesystem::path out = a.out;
  require_writable_dir(out.parent_path().empty() ? "." : out.parent_path(), false);

  const std::vector<Pose> X = objects::read_grasp_poses(a.grasps);
  refine::check_grasps(X);

  const std::optional<objects::ObjectModel> object =
      load_optional_object(a.objects, a.object, "refine");
  std::optional<Vec3> handover_point;
  if (!a.handover_point.empty()) {
    if (a.handover_point.size() != 3) fail("--handover-point", "expected x,y,z (m)");
    handover_point = Vec3(a.handover_point[0], a.handover_point[1], a.handover_point[2]);
  }
  // The learned stability classifier lives above refine: built here, the others by refine.
  std::vector<std::string> analytic = cfg.classifiers;
  std::erase(analytic, "stability");
  std::vector<refine::ClassifierPtr> classifiers;
  if (!analytic.empty())  // refused by their field, classifiers
    given.naming_fields([&] {
      classifiers =
          refine::make_classifiers(analytic, cfg, object ? &*object : nullptr, handover_point);
    });
  std::vector<Vec3> cloud;
  if (stability) {
    if (a.stability_model.empty())
      fail("--classifiers", "'stability' needs --stability-model MODEL.pt");
    LearnedStability learned =
        load_stability_classifier(a.stability_model, a.cloud, object ? &*object : nullptr);
    cloud = std::move(learned.cloud);
    const auto at = std::find(cfg.classifiers.begin(), cfg.classifiers.end(), "stability");
    classifiers.insert(classifiers.begin() + (at - cfg.classifiers.begin()), learned.classifier);
  }
  refine::Scene scene;
  scene.object = object ? &*object : nullptr;
  scene.cloud_O = cloud.empty() ? nullptr : &cloud;
  scene.X_OB = refine::base_in_object(cfg.execution);

  refine::RefineOptions options = refine::options_from_config(cfg, a.seed, a.threads);
  if (!a.budget_from.empty())
    options.budget = refine::matched_budget(refine::read_compute_used(a.budget_from), a.budget_by);

  const refine::RefineReport rep = refine::refine_with_report(X, classifiers, scene, options, cfg);
  for (const std::string& w : rep.warnings) spdlog::warn("{}", w);
  if (rep.reachable_initial) {
    std::size_t reachable = 0;
    for (auto v : *rep.reachable_initial) reachable += v;
    spdlog::info("{} of {} initial grasps are reachable", reachable, X.size());
  }
  const refine::RefineResult& r = rep.result;
  write_refine_file(out, rep);

  double before = 0, after = 0;
  for (std::size_t i = 0; i < r.n; ++i) {
    before += r.score(i, 0);
    after += r.final_score(i);
  }
  const double n = static_cast<double>(r.n);
  fmt::print(
      "refine: {} grasps, method {}, {} iterations ({}), mean score {:.4f} -> {:.4f}; "
      "{} value + {} gradient evaluations, {:.3f} s on {} threads -> {}\n",
      r.n, cfg.method, r.iterations, r.stop_reason, before / n, after / n, r.used.value_evaluations,
      r.used.gradient_evaluations, r.used.wall_s, a.threads, out.string());
}

}  // namespace

void add_refine_command(CLI::App& app) {
  auto args = std::make_shared<RefineArgs>();
  CLI::App* cmd = app.add_subcommand(
      "refine",
      "Refine grasps with a GraspFlow flow (kl, logd, js) or a baseline (mh, gradient) under\n"
      "the execution and handover classifiers, writing refined poses, per-iteration scores and\n"
      "the compute used (output layout: refine/include/graspflow/refine/output.h).");
  cmd->add_option("--grasps", args->grasps,
                  "Input grasps: HDF5 with /transforms or ACRONYM's "
                  "/grasps/transforms (N,4,4), object frame, m")
      ->required()
      ->check(ExistingFile);
  add_object_source_options(*cmd, args->objects);
  cmd->add_option("--object", args->object,
                  "Object name in the --objects set (the handover classifier takes the centroid "
                  "of its part handover.part; a set of one object needs no name). The old form "
                  "--object PATH (.json, mesh or DIR/NAME) still runs for this release");
  cmd->add_option("--handover-point", args->handover_point,
                  "x,y,z (m, object frame): the point the handover classifier keeps the grasp "
                  "away from, instead of the object's part centroid")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--classifiers", args->classifiers,
                  "Comma-separated classifiers: stability, execution, handover (default: from "
                  "the config, execution,handover)");
  cmd->add_option("--stability-model", args->stability_model,
                  "The stability classifier (TorchScript, graspflow train stability)")
      ->check(ExistingFile);
  cmd->add_option("--cloud", args->cloud,
                  "The observed cloud for 'stability' (graspflow observe); default: rendered "
                  "from the object as in training")
      ->check(ExistingFile);
  cmd->add_option("--method", args->method,
                  "kl | logd | js (GraspFlow flows), mh (Metropolis-Hastings), gradient "
                  "(GraspNet gradient ascent); default: from the config (kl)");
  cmd->add_option("--iterations", args->iterations,
                  "Iterations T (maximum if a budget is set); default: from the config (50)")
      ->check(PositiveInteger);
  cmd->add_option("--config", args->config, "YAML config (defaults: configs/refine.yaml)")
      ->check(ExistingFile);
  cmd->add_option("--seed", args->seed, "Random seed (per-grasp streams)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (results do not depend on it)")
      ->capture_default_str()
      ->check(PositiveInteger);
  cmd->add_option("--max-evaluations", args->max_evaluations,
                  "Budget: total grasp evaluations (overrides budget.max_evaluations)");
  cmd->add_option("--max-wall-s", args->max_wall_s,
                  "Budget: wall time in seconds (overrides budget.max_wall_s)");
  cmd->add_option("--budget-from", args->budget_from,
                  "Matched compute: take the budget from the compute used by this refine output "
                  "(e.g. give MH a KL flow's budget)")
      ->check(ExistingFile);
  cmd->add_option("--budget-by", args->budget_by,
                  "With --budget-from: match 'time' (wall seconds) or 'evaluations'")
      ->check(OneOf({"time", "evaluations"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Output HDF5 file (written atomically)")->required();
  cmd->callback([args] { run_guarded("refine", [&] { run_refine(*args); }); });
}

}  // namespace graspflow::cli
