#include "graspflow/bench/benchmark.h"

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <optional>

#include "graspflow/bench/coverage.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/rng.h"
#include "graspflow/learn/models.h"
#include "graspflow/refine/execution.h"
#include "graspflow/refine/handover.h"
#include "graspflow/refine/refine.h"
#include "graspflow/sim/labeler.h"
#include "graspflow/render/observation.h"
#include "graspflow/render/render.h"

namespace graspflow::bench {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

bool contains(const std::vector<std::string>& list, const std::string& x) {
  return std::find(list.begin(), list.end(), x) != list.end();
}

std::vector<const objects::ObjectModel*> select_objects(const std::vector<objects::ObjectModel>& objects,
                                                    const BenchObjects& config) {
  std::vector<const objects::ObjectModel*> out;
  std::map<std::string, int> taken;
  for (const auto& o : objects) {
    if (config.split != "all" && o.split != config.split) continue;
    if (config.per_category > 0 && taken[o.category] >= config.per_category) continue;
    ++taken[o.category];
    out.push_back(&o);
  }
  if (out.empty())
    fail("objects.split", "no object of split '{}' in the {} objects given", config.split,
         objects.size());
  return out;
}

// The judge: shake test, and the executability and handover tests of the classifier sets.
struct Judged {
  std::vector<std::uint8_t> stable, executable, handover_ok;

  // Whether grasp i meets the success criterion of classifier set `set`.
  bool success(std::size_t i, const std::string& set) const {
    return stable[i] && (set == "S" || executable[i]) && (set != "S+E+H" || handover_ok[i]);
  }
  std::int64_t successes(const std::string& set) const {
    std::int64_t n = 0;
    for (std::size_t i = 0; i < stable.size(); ++i) n += success(i, set);
    return n;
  }
  std::vector<Pose> successful(const std::vector<Pose>& X, const std::string& set) const {
    std::vector<Pose> out;
    for (std::size_t i = 0; i < X.size(); ++i)
      if (success(i, set)) out.push_back(X[i]);
    return out;
  }
};

// The stream of the coverage reference's candidate seed (ASCII "coverage").
constexpr std::uint64_t kReferenceStream = 0x636f766572616765;

struct ObjectContext {
  const objects::ObjectModel* object = nullptr;
  int labeler_index = 0;
  std::vector<Vec3> cloud;
  std::optional<Vec3> handle_O;  // centroid of the handover part, when the object has one
  refine::Observation obs;
};

// Time of one call of f, the median of `repeats`.
template <class F>
double median_time(F&& f, int repeats) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto start = Clock::now();
    f();
    t.push_back(seconds_since(start));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

std::vector<refine::ClassifierPtr> classifier_set(
    const std::string& set, const std::shared_ptr<const learn::StabilityModel>& stability,
    const BenchConfig& config, const ObjectContext& ctx) {
  std::vector<refine::ClassifierPtr> out{std::make_shared<learn::StabilityClassifier>(stability)};
  if (set == "S+E" || set == "S+E+H")
    out.push_back(std::make_shared<refine::ExecutionClassifier>(config.execution));
  if (set == "S+E+H")
    out.push_back(std::make_shared<refine::HandoverClassifier>(config.handover, *ctx.handle_O));
  return out;
}

std::string temp_folder_for(const fs::path& out) {
  return (out.parent_path() / fmt::format(".{}.partial-{}", out.filename().string(), ::getpid()))
      .string();
}

void render_snapshot(const objects::ObjectModel& object, const std::vector<Pose>& X,
                     const std::vector<std::uint8_t>& stable, const BenchSnapshots& config,
                     const fs::path& path) {
  render::RenderSceneOptions scene;
  scene.max_width = config.width;
  scene.max_height = config.height;
  render::OffscreenRenderer renderer(object, scene);
  render::CameraSpec camera;
  camera.lookat = object.bounds().center();
  camera.distance_m = std::max(0.4, 3.0 * object.bounds().sizes().norm());
  camera.width = config.width;
  camera.height = config.height;
  std::vector<render::HandOverlay> hands;
  for (std::size_t i = 0; i < X.size() && i < static_cast<std::size_t>(config.grasps); ++i) {
    render::HandOverlay h;
    h.X_OG = X[i];
    h.color = stable[i] ? render::Rgba{0.2f, 0.8f, 0.2f, 0.45f} : render::Rgba{0.9f, 0.2f, 0.2f, 0.45f};
    hands.push_back(h);
  }
  render::write_png(path, renderer.render(camera, hands));
}

}  // namespace

void check_bench_config(const BenchConfig& config) {
  validate_config(config);
  for (const auto& s : config.samplers)
    if (s != "vae" && s != "antipodal")
      fail("samplers", "unknown sampler '{}' (known: vae, antipodal)", s);
  for (const auto& m : config.methods) {
    refine::parse_method(m);
    if (m == "js") fail("methods", "js is not part of the benchmark (kl, logd, mh, gradient)");
  }
  if (!contains(config.methods, "kl"))
    fail("methods", "must include kl: the other methods' compute is matched to its");
  for (const auto& c : config.classifier_sets)
    if (c != "S" && c != "S+E" && c != "S+E+H")
      fail("classifier_sets", "unknown set '{}' (known: S, S+E, S+E+H)", c);
  if (config.samplers.empty() || config.classifier_sets.empty())
    fail("samplers", "the benchmark needs at least one sampler and one classifier set");
  check_antipodal_config(config.antipodal);
}

namespace {

BenchOutcome run_into(const std::vector<objects::ObjectModel>& all_objects, const BenchConfig& config,
                      const BenchOptions& options, const std::string& temp) {
  const auto start = Clock::now();
  const ZeroBefore zero_before =
      config.zero_before == "exclude" ? ZeroBefore::exclude : ZeroBefore::add_one;

  const std::vector<const objects::ObjectModel*> objects = select_objects(all_objects, config.objects);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(options.threads));
  // One LibTorch thread: on 200-grasp chunks its intra-op threads cost more than they give
  // (graspflow benchmark stability: 0.39 s per 1000 grasps with gradients on 1, 0.59 s on 2).
  learn::set_torch_threads(1);
  const auto stability = std::make_shared<const learn::StabilityModel>(
      learn::StabilityModel::load(config.models.stability));
  std::optional<learn::VaeModel> vae;
  if (contains(config.samplers, "vae")) vae = learn::VaeModel::load(config.models.vae);

  std::vector<objects::ObjectModel> judged_objects;
  for (const auto* o : objects) judged_objects.push_back(*o);
  sim::LabelConfig label;
  label.world = config.judge.world;
  label.shake = config.judge.shake;
  // The labeler's own candidates are the coverage reference (label_range); the judged samples
  // and refined grasps are given poses (label_poses), which these fields do not affect.
  const BenchCoverage& cov = config.coverage;
  const double cov_angle_rad = cov.angle_deg * std::numbers::pi / 180;
  label.seed = Rng(config.seed, {kReferenceStream}).next_u64();
  label.grasps_per_object = cov.reference_candidates;
  label.candidates = cov.candidates;
  sim::Labeler labeler(judged_objects, label);
  double reference_s = 0;
  const refine::ExecutionClassifier execution(config.execution);

  // The runs to do, for the progress display.
  const std::size_t total_runs = objects.size() * config.samplers.size() *
                                 config.classifier_sets.size() * config.methods.size();
  Progress progress("bench", total_runs, options.progress);

  BenchReport report;
  report.title = "graspflow refinement benchmark";
  report.config_yaml = config_to_yaml(config);
  report.seed = config.seed;

  bool snapshot_done = !config.snapshots.enabled;
  std::vector<std::string> notes;
  for (std::size_t oi = 0; oi < objects.size(); ++oi) {
    ObjectContext ctx;
    ctx.object = objects[oi];
    ctx.labeler_index = static_cast<int>(oi);
    ctx.cloud = learn::observe_cloud(*ctx.object, config.clouds, 0);
    ctx.obs.object = ctx.object;
    ctx.obs.cloud_O = &ctx.cloud;
    ctx.obs.X_OB = refine::base_in_object(config.execution);
    ctx.handle_O = ctx.object->part_centroid(config.handover.part);
    const std::optional<refine::HandoverClassifier> handover =
        ctx.handle_O ? std::optional<refine::HandoverClassifier>(std::in_place, config.handover,
                                                                 *ctx.handle_O)
                     : std::nullopt;

    auto judge_records = [&](const std::vector<sim::GraspRecord>& records) {
      Judged j;
      for (const sim::GraspRecord& r : records) {
        j.stable.push_back(r.result.outcome == sim::Outcome::kHeld);
        const auto s = execution.solve(refine::ExecutionClassifier::flange_pose(r.X_OG, ctx.obs));
        j.executable.push_back(s.reachable && s.w >= config.execution.w_th);
        j.handover_ok.push_back(handover ? handover->logit(r.X_OG, ctx.obs) > 0 : 0);
      }
      return j;
    };
    auto judge = [&](const std::vector<Pose>& X) {
      return judge_records(labeler.label_poses(ctx.labeler_index, X));
    };

    // The coverage reference: the labeler's candidates for this object, judged.
    std::vector<Pose> X_reference;
    Judged reference;
    if (cov.enabled) {
      progress.set_label(fmt::format("bench {} reference", ctx.object->name));
      const auto reference_start = Clock::now();
      const auto per_object = static_cast<std::uint64_t>(cov.reference_candidates);
      const auto records = labeler.label_range(oi * per_object, (oi + 1) * per_object);
      for (const sim::GraspRecord& r : records) X_reference.push_back(r.X_OG);
      reference = judge_records(records);
      reference_s += seconds_since(reference_start);
    }

    for (std::size_t si = 0; si < config.samplers.size(); ++si) {
      const std::string& sampler = config.samplers[si];
      progress.set_label(fmt::format("bench {} {} sample", ctx.object->name, sampler));
      std::vector<Pose> X0;
      const auto n = static_cast<std::size_t>(config.grasps_per_object);
      if (sampler == "vae") {
        X0 = vae->sample(ctx.cloud, n, config.seed, oi);
      } else {
        render::ObservationConfig observation = config.clouds.observation;
        const render::Observation fused = render::observe_fused(*ctx.object, observation);
        OrientedCloud cloud{fused.points, fused.normals};
        const AntipodalSampler antipodal(*ctx.object, std::move(cloud), config.antipodal);
        for (const SampledGrasp& g : antipodal.sample(n, config.seed + oi)) X0.push_back(g.X_OG);
      }
      const Judged before = judge(X0);
      if (X0.size() < n)
        notes.push_back(fmt::format("{}: the {} sampler gave {} of {} grasps", ctx.object->name,
                                    sampler, X0.size(), n));

      for (const std::string& set : config.classifier_sets) {
        std::vector<Pose> reference_set;
        std::optional<double> coverage_before;
        std::int64_t distinct_before = -1;
        if (cov.enabled) {
          reference_set = reference.successful(X_reference, set);
          const std::vector<Pose> ok = before.successful(X0, set);
          coverage_before = coverage(reference_set, ok, cov.radius_m, cov_angle_rad);
          distinct_before = distinct_count(ok, cov.radius_m, cov_angle_rad);
        }
        auto row_base = [&] {
          BenchRow row;
          row.object = ctx.object->name;
          row.category = ctx.object->category;
          row.sampler = sampler;
          row.classifiers = set;
          row.grasps = static_cast<std::int64_t>(X0.size());
          row.stable_before = before.successes("S");
          row.success_before = before.successes(set);
          if (cov.enabled) {
            row.reference_held = reference.successes("S");
            row.reference_successes = static_cast<std::int64_t>(reference_set.size());
            row.coverage_before = coverage_before;
            row.distinct_before = distinct_before;
          }
          return row;
        };
        if (set == "S+E+H" && !ctx.handle_O) {
          for (const std::string& method : config.methods) {
            BenchRow row = row_base();
            row.method = method;
            row.skipped = true;
            row.note = fmt::format("skipped: no '{}' part", config.handover.part);
            report.rows.push_back(row);
            progress.add();
          }
          continue;
        }
        if (X0.empty()) {
          for (const std::string& method : config.methods) {
            BenchRow row = row_base();
            row.method = method;
            row.skipped = true;
            row.note = "skipped: the sampler gave no grasp";
            report.rows.push_back(row);
            progress.add();
          }
          continue;
        }
        const auto classifiers = classifier_set(set, stability, config, ctx);
        // r = cost of a value-and-gradient evaluation over a value-only one, measured here.
        double gradient_cost = config.gradient_cost;
        if (gradient_cost <= 0) {
          std::vector<double> logit(X0.size());
          std::vector<refine::Tangent> grad(X0.size());
          std::vector<std::size_t> ids(X0.size());
          for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = i;
          auto eval = [&](bool with_gradient) {
            for (const auto& c : classifiers)
              c->evaluate(
                  X0, ids, ctx.obs, nullptr, logit,
                  with_gradient ? std::span<refine::Tangent>(grad) : std::span<refine::Tangent>());
          };
          // Warm-up first: LibTorch's graph executor profiles and optimises a graph on its
          // first runs (separately with and without gradients), which would inflate either.
          eval(false);
          eval(true);
          const double tv = median_time([&] { eval(false); }, 5);
          const double tg = median_time([&] { eval(true); }, 5);
          gradient_cost = std::max(1.0, tg / std::max(tv, 1e-9));
        }
        refine::ComputeUsed flow_used;
        bool have_flow = false;
        double flow_cost = 0;
        // kl first: the others are matched to it.
        std::vector<std::string> order{"kl"};
        for (const auto& m : config.methods)
          if (m != "kl") order.push_back(m);
        for (const std::string& method : order) {
          progress.set_label(
              fmt::format("bench {} {} {} {}", ctx.object->name, sampler, set, method));
          refine::RefineOptions ro;
          ro.method = refine::parse_method(method);
          ro.flow = config.flow;
          ro.mh = config.mh;
          ro.gradient = config.gradient;
          ro.seed = config.seed + 1000003 * oi + 7919 * si;
          ro.threads = options.threads;
          ro.iterations =
              method == "gradient" ? config.gradient_iterations : config.flow_iterations;
          BenchRow row = row_base();
          row.method = method;
          if (method == "mh") {
            ro.iterations = 1000000;  // until the budget stops it
            if (!have_flow) fail("bench", "internal: mh before kl");
            if (config.mh_match == "cost") {
              ro.budget.max_evaluations = static_cast<std::int64_t>(flow_cost);
              row.budget_cost_units = flow_cost;
            } else {
              ro.budget.max_wall_s = flow_used.wall_s;
              row.budget_wall_s = flow_used.wall_s;
            }
          }
          const refine::RefineResult r = refine::refine(X0, classifiers, ctx.obs, ro);
          const Judged after = judge(r.X_OG);
          row.stable_after = after.successes("S");
          row.success_after = after.successes(set);
          if (cov.enabled) {
            const std::vector<Pose> ok = after.successful(r.X_OG, set);
            row.coverage_after = coverage(reference_set, ok, cov.radius_m, cov_angle_rad);
            row.distinct_after = distinct_count(ok, cov.radius_m, cov_angle_rad);
          }
          // Executability after refinement for every set, so S can be compared with S+E.
          row.executable_after = row.stable_executable_after = 0;
          for (std::size_t i = 0; i < after.executable.size(); ++i) {
            row.executable_after += after.executable[i];
            row.stable_executable_after += after.executable[i] && after.stable[i];
          }
          row.value_evaluations = r.used.value_evaluations;
          row.gradient_evaluations = r.used.gradient_evaluations;
          row.cost_units = static_cast<double>(r.used.value_evaluations) +
                           gradient_cost * static_cast<double>(r.used.gradient_evaluations);
          row.wall_s = r.used.wall_s;
          row.note = fmt::format("{} iterations ({}); gradient/value cost {:.2f}", r.iterations,
                                 r.stop_reason, gradient_cost);
          if (method == "kl") {
            have_flow = true;
            flow_used = r.used;
            flow_cost = row.cost_units;
          }
          if (!snapshot_done && method == "kl" && set == "S") {
            render_snapshot(*ctx.object, X0, before.stable, config.snapshots,
                            fs::path(temp) / "snapshot_before.png");
            render_snapshot(*ctx.object, r.X_OG, after.stable, config.snapshots,
                            fs::path(temp) / "snapshot_after.png");
            report.images.push_back("snapshot_before.png");
            report.images.push_back("snapshot_after.png");
            notes.push_back(fmt::format(
                "snapshots: {}, {} grasps of the {} sampler before and after kl (S); green = "
                "stable in the shake test, red = not",
                ctx.object->name,
                std::min<int>(config.snapshots.grasps, static_cast<int>(X0.size())), sampler));
            snapshot_done = true;
          }
          report.rows.push_back(row);
          progress.add();
        }
      }
    }
    if (options.progress) {  // one line per object, for logs (the bar is terminal-only)
      const double elapsed = seconds_since(start);
      std::fprintf(
          stderr, "bench: %zu/%zu objects done (%s), %.0f s, ETA %.0f s\n", oi + 1, objects.size(),
          ctx.object->name.c_str(), elapsed,
          elapsed / static_cast<double>(oi + 1) * static_cast<double>(objects.size() - oi - 1));
    }
  }
  progress.finish();
  fill_relative_improvements(report.rows, zero_before);

  BenchOutcome outcome;
  // Thresholds.
  const BenchThresholds& th = config.thresholds;
  if (th.min_kl_median_improvement > 0)
    for (const GroupSummary& g : summarize_groups(report.rows)) {
      if (g.method != "kl" || g.classifiers != "S") continue;
      if (g.relative_improvement.n == 0)  // no object had a success before: nothing to judge
        notes.push_back(
            fmt::format("threshold on kl (S) from {} samples not checked: no object "
                        "with a successful grasp before refinement",
                        g.sampler));
      else if (!(g.relative_improvement.median >= th.min_kl_median_improvement))
        outcome.threshold_failures.push_back(
            fmt::format("kl (S) from {} samples: median relative improvement {:.3f} < {:.3f}",
                        g.sampler, g.relative_improvement.median, th.min_kl_median_improvement));
    }
  if (th.max_budget_excess >= 0)
    for (const ComputeCheck& c : compute_checks(report.rows))
      if (c.cost_ratio > 1 + th.max_budget_excess)
        outcome.threshold_failures.push_back(
            fmt::format("{} on {} ({}, {}): cost {:.4g} is {:.3f} x the flow's (limit {:.2f})",
                        c.method, c.object, c.sampler, c.classifiers, c.cost_units, c.cost_ratio,
                        1 + th.max_budget_excess));

  outcome.wall_s = seconds_since(start);
  report.settings = {
      {"config", options.config_file.empty() ? "(built-in defaults)" : options.config_file},
      {"objects", fmt::format("{} ({} split)", objects.size(), config.objects.split)},
      {"grasps per object and sampler",
       fmt::format("{} (the paper: 5000)", config.grasps_per_object)},
      {"samplers", fmt::format("{}", fmt::join(config.samplers, ", "))},
      {"methods", fmt::format("{}", fmt::join(config.methods, ", "))},
      {"classifier sets", fmt::format("{}", fmt::join(config.classifier_sets, ", "))},
      {"flow",
       fmt::format("{} iterations, eta_trans {}, eta_rot {}, gamma {}", config.flow_iterations,
                   config.flow.eta_trans, config.flow.eta_rot, config.flow.gamma)},
      {"MH budget", config.mh_match == "cost"
                        ? "the flow's cost in value-evaluation units (gradient evaluations "
                          "weighted by their measured cost)"
                        : "the flow's wall time"},
      {"objects with no success before", config.zero_before == "exclude"
                                             ? "excluded from medians and tests (listed)"
                                             : "counted as (after + 1) / (before + 1)"},
      {"coverage",
       cov.enabled
           ? fmt::format("reference of {} candidates per object from the labeler's sampler, "
                         "judged as the samples ({:.0f} s in all); same grasp: pad centres "
                         "within {} cm and rotation within {} deg, a turn by pi about the "
                         "approach axis being the same grasp",
                         cov.reference_candidates, reference_s, 100 * cov.radius_m, cov.angle_deg)
           : "not computed (coverage.enabled: false)"},
      {"models", fmt::format("{}, {}", config.models.stability, config.models.vae)},
      {"threads", std::to_string(options.threads)},
      {"wall time", fmt::format("{:.0f} s", outcome.wall_s)},
      {"thresholds", outcome.threshold_failures.empty()
                         ? "passed"
                         : fmt::format("FAILED: {}", fmt::join(outcome.threshold_failures, "; "))},
  };
  for (const auto& n : notes) report.settings.emplace_back("note", n);

  write_file_atomically(fs::path(temp) / "config.yaml", report.config_yaml);
  write_results_json(fs::path(temp) / "results.json", report);
  write_results_csv(fs::path(temp) / "results.csv", report.rows);
  write_plots(fs::path(temp) / "results.json", temp);
  report.images.insert(report.images.begin(), "boxplots.png");
  if (cov.enabled) report.images.insert(report.images.begin() + 1, "coverage.png");
  write_markdown_report(fs::path(temp) / "report.md", report);
  outcome.report = std::move(report);
  return outcome;
}

}  // namespace

BenchOutcome run_benchmark(const std::vector<objects::ObjectModel>& objects, const BenchConfig& config,
                           const BenchOptions& options) {
  check_bench_config(config);
  if (options.out.empty()) fail("bench", "no output folder (--out)");
  if (fs::exists(options.out) && !options.force)
    fail(options.out.string(), "exists: give another --out, or --force to replace it");
  require_writable_dir(options.out.has_parent_path() ? options.out.parent_path() : ".", true);
  const std::string temp = temp_folder_for(options.out);
  fs::remove_all(temp);
  fs::create_directories(temp);
  BenchOutcome outcome;
  try {
    outcome = run_into(objects, config, options, temp);
  } catch (...) {
    fs::remove_all(temp);  // never a half-written report
    throw;
  }
  // Publish: the finished folder replaces the old one (if forced) in two renames.
  if (fs::exists(options.out)) {
    const fs::path old = temp + ".old";
    fs::rename(options.out, old);
    fs::rename(temp, options.out);
    fs::remove_all(old);
  } else {
    fs::rename(temp, options.out);
  }
  return outcome;
}

}  // namespace graspflow::bench
