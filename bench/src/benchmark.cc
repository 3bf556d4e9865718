#include "graspflow/bench/benchmark.h"

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string_view>
#include <utility>

#include "graspflow/bench/coverage.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/enum_names.h"
#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/rng.h"
#include "graspflow/learn/models.h"
#include "graspflow/refine/execution.h"
#include "graspflow/refine/handover.h"
#include "graspflow/refine/refine.h"
#include "graspflow/render/observation.h"
#include "graspflow/render/render.h"
#include "graspflow/sim/labeler.h"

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

std::vector<const objects::ObjectModel*> select_objects(
    const std::vector<objects::ObjectModel>& objects, const BenchObjects& config) {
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

// The classifier sets of reference section 7, parsed once from config.classifier_sets.
enum class ClassifierSet { kS, kSE, kSEH };

constexpr auto kClassifierSetNames = enum_names<ClassifierSet>({
    {ClassifierSet::kS, "S"},
    {ClassifierSet::kSE, "S+E"},
    {ClassifierSet::kSEH, "S+E+H"},
});
static_assert(kClassifierSetNames.unique());

std::string set_name(ClassifierSet set) { return kClassifierSetNames.name(set); }

// Fails naming the field classifier_sets on an unknown name.
std::vector<ClassifierSet> parse_classifier_sets(const std::vector<std::string>& names) {
  std::vector<ClassifierSet> out;
  for (const std::string& name : names) {
    const std::optional<ClassifierSet> set = kClassifierSetNames.parse(name);
    if (!set)
      fail("classifier_sets", "unknown set '{}' (known: {})", name,
           kClassifierSetNames.joined(", "));
    out.push_back(*set);
  }
  return out;
}

// The seeds of a run's random draws besides the coverage reference's (kReferenceStream). They
// are derived by hand, not through Rng streams, and must stay so: changing them changes every
// benchmark's samples and refinements. `object` is the object's index in the run, `sampler`
// the sampler's in config.samplers.
std::uint64_t antipodal_seed(std::uint64_t seed, std::uint64_t object) { return seed + object; }
std::uint64_t refine_seed(std::uint64_t seed, std::uint64_t object, std::uint64_t sampler) {
  return seed + 1000003 * object + 7919 * sampler;
}

// The judge's verdicts on grasps: shake test, and the executability and handover tests of the
// classifier sets.
struct Judged {
  std::vector<std::uint8_t> stable, executable, handover_ok;

  // Whether grasp i meets the success criterion of classifier set `set`.
  bool success(std::size_t i, ClassifierSet set) const {
    return stable[i] && (set == ClassifierSet::kS || executable[i]) &&
           (set != ClassifierSet::kSEH || handover_ok[i]);
  }
  std::int64_t successes(ClassifierSet set) const {
    std::int64_t n = 0;
    for (std::size_t i = 0; i < stable.size(); ++i) n += success(i, set);
    return n;
  }
  std::vector<Pose> successful(const std::vector<Pose>& X, ClassifierSet set) const {
    std::vector<Pose> out;
    for (std::size_t i = 0; i < X.size(); ++i)
      if (success(i, set)) out.push_back(X[i]);
    return out;
  }
};

// The stream of the coverage reference's candidate seed (ASCII "coverage").
constexpr std::uint64_t kReferenceStream = 0x636f766572616765;

// One object of the run and what the classifiers and the judge see of it. Not copyable: the
// scene points into the context's own cloud.
struct ObjectContext {
  ObjectContext(const objects::ObjectModel& o, std::size_t index, const BenchConfig& config)
      : object(&o),
        object_index(index),
        labeler_index(static_cast<int>(index)),
        cloud(learn::observe_cloud(o, config.clouds, 0)) {
    scene.object = object;
    scene.cloud_O = &cloud;
    scene.X_OB = refine::base_in_object(config.execution);
    handle_O = object->part_centroid(config.handover.part);
    if (handle_O) handover.emplace(config.handover, *handle_O);
  }
  ObjectContext(const ObjectContext&) = delete;
  ObjectContext& operator=(const ObjectContext&) = delete;

  const objects::ObjectModel* object = nullptr;
  std::size_t object_index = 0;  // in the run
  int labeler_index = 0;
  std::vector<Vec3> cloud;
  std::optional<Vec3> handle_O;  // centroid of the handover part, when the object has one
  std::optional<refine::HandoverClassifier> handover;  // the judge's, when there is a handle
  refine::Scene scene;
};

// The coverage reference of an object: the labeler's candidates, judged (empty when coverage
// is disabled).
struct Reference {
  std::vector<Pose> X_OG;
  Judged judged;
};

// One sampler's grasps on one object, judged before refinement.
struct Samples {
  std::size_t sampler_index = 0;  // in config.samplers
  std::string sampler;
  std::vector<Pose> X_OG;
  Judged before;
};

// What the rows of one object, sampler and classifier set share.
struct RowGroup {
  const ObjectContext& ctx;
  const Reference& reference;
  const Samples& samples;
  ClassifierSet set;
  std::vector<Pose> reference_set;  // the reference grasps meeting the set's criterion
  std::optional<double> coverage_before;
  std::int64_t distinct_before = -1;
};

// The flow's compute, which MH's budget is matched to.
struct FlowCompute {
  bool done = false;
  refine::ComputeUsed used;
  double cost_units = 0;
};

// The coverage's same-grasp angle in radians.
double angle_rad(const BenchCoverage& cov) { return cov.angle_deg * std::numbers::pi / 180; }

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
    ClassifierSet set, const std::shared_ptr<const learn::StabilityModel>& stability,
    const BenchConfig& config, const ObjectContext& ctx) {
  std::vector<refine::ClassifierPtr> out{std::make_shared<learn::StabilityClassifier>(stability)};
  if (set == ClassifierSet::kSE || set == ClassifierSet::kSEH)
    out.push_back(std::make_shared<refine::ExecutionClassifier>(config.execution));
  if (set == ClassifierSet::kSEH)
    out.push_back(std::make_shared<refine::HandoverClassifier>(config.handover, *ctx.handle_O));
  return out;
}

// r = the time of a value-and-gradient evaluation of the classifiers on X_OG over a value-only
// one (at least 1).
double measure_gradient_cost(const std::vector<refine::ClassifierPtr>& classifiers,
                             const std::vector<Pose>& X_OG, const refine::Scene& scene) {
  std::vector<double> logit(X_OG.size());
  std::vector<refine::Tangent> grad(X_OG.size());
  std::vector<std::size_t> ids(X_OG.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = i;
  auto eval = [&](bool with_gradient) {
    for (const auto& c : classifiers)
      c->evaluate(X_OG, ids, scene, nullptr, logit,
                  with_gradient ? std::span<refine::Tangent>(grad) : std::span<refine::Tangent>());
  };
  // Warm-up first: LibTorch's graph executor profiles and optimises a graph on its first runs
  // (separately with and without gradients), which would inflate either.
  eval(false);
  eval(true);
  const double tv = median_time([&] { eval(false); }, 5);
  const double tg = median_time([&] { eval(true); }, 5);
  return std::max(1.0, tg / std::max(tv, 1e-9));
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
    h.color =
        stable[i] ? render::Rgba{0.2f, 0.8f, 0.2f, 0.45f} : render::Rgba{0.9f, 0.2f, 0.2f, 0.45f};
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
    try {
      refine::parse_method(m);
    } catch (const Error& e) {  // refine's "method": here it is the list's field
      throw Error("methods", e.detail());
    }
    if (m == "js") fail("methods", "js is not part of the benchmark (kl, logd, mh, gradient)");
  }
  if (!contains(config.methods, "kl"))
    fail("methods", "[{}] must include kl: the other methods' compute budget is matched to kl's",
         fmt::join(config.methods, ", "));
  parse_classifier_sets(config.classifier_sets);
  if (config.samplers.empty() || config.classifier_sets.empty())
    fail("samplers", "the benchmark needs at least one sampler and one classifier set");
  check_antipodal_config(config.antipodal, "antipodal.");
}

namespace {

sim::LabelConfig judge_label_config(const BenchConfig& config) {
  sim::LabelConfig label;
  label.world = config.judge.world;
  label.shake = config.judge.shake;
  // The labeler's own candidates are the coverage reference (label_range); the judged samples
  // and refined grasps are given poses (label_poses), which these fields do not affect.
  label.seed = Rng(config.seed, {kReferenceStream}).next_u64();
  label.grasps_per_object = config.coverage.reference_candidates;
  label.candidates = config.coverage.candidates;
  return label;
}

std::vector<objects::ObjectModel> copies(const std::vector<const objects::ObjectModel*>& objects) {
  std::vector<objects::ObjectModel> out;
  for (const auto* o : objects) out.push_back(*o);
  return out;
}

// One benchmark run, the steps of benchmark.h: per object its cloud and coverage reference,
// per sampler its judged grasps, per classifier set and method a refinement judged after.
class BenchRun {
 public:
  BenchRun(const std::vector<const objects::ObjectModel*>& objects, const BenchConfig& config,
           const BenchOptions& options, const std::string& temp)
      : objects_(objects),
        config_(config),
        options_(options),
        temp_(temp),
        classifier_sets_(parse_classifier_sets(config.classifier_sets)),
        stability_(std::make_shared<const learn::StabilityModel>(
            learn::StabilityModel::load(config.models.stability))),
        vae_(contains(config.samplers, "vae")
                 ? std::optional<learn::VaeModel>(learn::VaeModel::load(config.models.vae))
                 : std::nullopt),
        labeler_(copies(objects), judge_label_config(config)),
        execution_(config.execution),
        progress_("bench",
                  objects.size() * config.samplers.size() * config.classifier_sets.size() *
                      config.methods.size(),
                  options.progress),
        snapshot_done_(!config.snapshots.enabled) {
    report_.title = "graspflow refinement benchmark";
    report_.config_yaml = config_to_yaml(config);
    report_.seed = config.seed;
  }

  // Every object's rows, then the relative improvements.
  void run(Clock::time_point start);
  BenchReport& report() { return report_; }
  std::vector<std::string>& notes() { return notes_; }
  double reference_s() const { return reference_s_; }

 private:
  void run_object(const ObjectContext& ctx);
  Judged judge_records(const ObjectContext& ctx, const std::vector<sim::GraspRecord>& records);
  Judged judge(const ObjectContext& ctx, const std::vector<Pose>& X_OG);
  Reference reference(const ObjectContext& ctx);
  Samples sample(const ObjectContext& ctx, std::size_t sampler_index);
  void run_set(const ObjectContext& ctx, const Reference& reference, const Samples& samples,
               ClassifierSet set);
  BenchRow base_row(const RowGroup& group) const;
  void add_skipped_rows(const RowGroup& group, const std::string& note);
  BenchRow run_method(const RowGroup& group, const std::string& method,
                      const std::vector<refine::ClassifierPtr>& classifiers, double gradient_cost,
                      FlowCompute& flow);
  void snapshot(const RowGroup& group, const std::vector<Pose>& X_after, const Judged& after);

  const std::vector<const objects::ObjectModel*>& objects_;
  const BenchConfig& config_;
  const BenchOptions& options_;
  const std::string& temp_;
  const std::vector<ClassifierSet> classifier_sets_;
  const std::shared_ptr<const learn::StabilityModel> stability_;
  const std::optional<learn::VaeModel> vae_;
  sim::Labeler labeler_;
  const refine::ExecutionClassifier execution_;
  Progress progress_;
  BenchReport report_;
  std::vector<std::string> notes_;
  bool snapshot_done_;
  double reference_s_ = 0;
};

void BenchRun::run(Clock::time_point start) {
  for (std::size_t oi = 0; oi < objects_.size(); ++oi) {
    const ObjectContext ctx(*objects_[oi], oi, config_);
    run_object(ctx);
    if (options_.progress) {  // one line per object, for logs (the bar is terminal-only)
      const double elapsed = seconds_since(start);
      notice("bench", fmt::format("{}/{} objects done ({}), {:.0f} s, ETA {:.0f} s", oi + 1,
                                  objects_.size(), ctx.object->name, elapsed,
                                  elapsed / static_cast<double>(oi + 1) *
                                      static_cast<double>(objects_.size() - oi - 1)));
    }
  }
  progress_.finish();
  fill_relative_improvements(
      report_.rows, config_.zero_before == "exclude" ? ZeroBefore::kExclude : ZeroBefore::kAddOne);
}

void BenchRun::run_object(const ObjectContext& ctx) {
  const Reference ref = reference(ctx);
  for (std::size_t si = 0; si < config_.samplers.size(); ++si) {
    const Samples samples = sample(ctx, si);
    for (const ClassifierSet set : classifier_sets_) run_set(ctx, ref, samples, set);
  }
}

Judged BenchRun::judge_records(const ObjectContext& ctx,
                               const std::vector<sim::GraspRecord>& records) {
  Judged j;
  for (const sim::GraspRecord& r : records) {
    j.stable.push_back(r.result.outcome == sim::Outcome::kHeld);
    const auto s = execution_.solve(refine::ExecutionClassifier::flange_pose(r.X_OG, ctx.scene));
    j.executable.push_back(s.reachable && s.w >= config_.execution.w_th);
    j.handover_ok.push_back(ctx.handover ? ctx.handover->logit(r.X_OG, ctx.scene) > 0 : 0);
  }
  return j;
}

Judged BenchRun::judge(const ObjectContext& ctx, const std::vector<Pose>& X_OG) {
  return judge_records(ctx, labeler_.label_poses(ctx.labeler_index, X_OG));
}

Reference BenchRun::reference(const ObjectContext& ctx) {
  Reference ref;
  const BenchCoverage& cov = config_.coverage;
  if (!cov.enabled) return ref;
  progress_.set_label(fmt::format("bench {} reference", ctx.object->name));
  const auto reference_start = Clock::now();
  const auto per_object = static_cast<std::uint64_t>(cov.reference_candidates);
  const auto oi = static_cast<std::uint64_t>(ctx.object_index);
  const auto records = labeler_.label_range(oi * per_object, (oi + 1) * per_object);
  for (const sim::GraspRecord& r : records) ref.X_OG.push_back(r.X_OG);
  ref.judged = judge_records(ctx, records);
  reference_s_ += seconds_since(reference_start);
  return ref;
}

Samples BenchRun::sample(const ObjectContext& ctx, std::size_t sampler_index) {
  Samples s;
  s.sampler_index = sampler_index;
  s.sampler = config_.samplers[sampler_index];
  progress_.set_label(fmt::format("bench {} {} sample", ctx.object->name, s.sampler));
  const auto n = static_cast<std::size_t>(config_.grasps_per_object);
  if (s.sampler == "vae") {
    s.X_OG = vae_->sample(ctx.cloud, n, config_.seed, ctx.object_index);
  } else {
    render::ObservationConfig observation = config_.clouds.observation;
    const render::Observation fused = render::observe_fused(*ctx.object, observation);
    OrientedCloud cloud{fused.points, fused.normals};
    const AntipodalSampler antipodal(*ctx.object, std::move(cloud), config_.antipodal);
    for (const SampledGrasp& g :
         antipodal.sample(n, antipodal_seed(config_.seed, ctx.object_index)))
      s.X_OG.push_back(g.X_OG);
  }
  s.before = judge(ctx, s.X_OG);
  if (s.X_OG.size() < n)
    notes_.push_back(fmt::format("{}: the {} sampler gave {} of {} grasps", ctx.object->name,
                                 s.sampler, s.X_OG.size(), n));
  return s;
}

void BenchRun::run_set(const ObjectContext& ctx, const Reference& reference, const Samples& samples,
                       ClassifierSet set) {
  const BenchCoverage& cov = config_.coverage;
  const double cov_angle_rad = angle_rad(cov);
  RowGroup group{ctx, reference, samples, set, {}, std::nullopt, -1};
  if (cov.enabled) {
    group.reference_set = reference.judged.successful(reference.X_OG, set);
    const std::vector<Pose> ok = samples.before.successful(samples.X_OG, set);
    group.coverage_before = coverage(group.reference_set, ok, cov.radius_m, cov_angle_rad);
    group.distinct_before = distinct_count(ok, cov.radius_m, cov_angle_rad);
  }
  if (set == ClassifierSet::kSEH && !ctx.handle_O) {
    add_skipped_rows(group, fmt::format("skipped: no '{}' part", config_.handover.part));
    return;
  }
  if (samples.X_OG.empty()) {
    add_skipped_rows(group, "skipped: the sampler gave no grasp");
    return;
  }

  const auto classifiers = classifier_set(set, stability_, config_, ctx);
  // r = cost of a value-and-gradient evaluation over a value-only one, measured here.
  const double gradient_cost = config_.gradient_cost > 0
                                   ? config_.gradient_cost
                                   : measure_gradient_cost(classifiers, samples.X_OG, ctx.scene);
  // kl first: the others are matched to it.
  std::vector<std::string> order{"kl"};
  for (const auto& m : config_.methods)
    if (m != "kl") order.push_back(m);
  FlowCompute flow;
  for (const std::string& method : order) {
    report_.rows.push_back(run_method(group, method, classifiers, gradient_cost, flow));
    progress_.add();
  }
}

BenchRow BenchRun::base_row(const RowGroup& group) const {
  BenchRow row;
  row.object = group.ctx.object->name;
  row.category = group.ctx.object->category;
  row.sampler = group.samples.sampler;
  row.classifiers = set_name(group.set);
  row.grasps = static_cast<std::int64_t>(group.samples.X_OG.size());
  row.stable_before = group.samples.before.successes(ClassifierSet::kS);
  row.success_before = group.samples.before.successes(group.set);
  if (config_.coverage.enabled) {
    row.reference_held = group.reference.judged.successes(ClassifierSet::kS);
    row.reference_successes = static_cast<std::int64_t>(group.reference_set.size());
    row.coverage_before = group.coverage_before;
    row.distinct_before = group.distinct_before;
  }
  return row;
}

// A row per method (in config.methods' order) for a set that cannot run.
void BenchRun::add_skipped_rows(const RowGroup& group, const std::string& note) {
  for (const std::string& method : config_.methods) {
    BenchRow row = base_row(group);
    row.method = method;
    row.skipped = true;
    row.note = note;
    report_.rows.push_back(row);
    progress_.add();
  }
}

BenchRow BenchRun::run_method(const RowGroup& group, const std::string& method,
                              const std::vector<refine::ClassifierPtr>& classifiers,
                              double gradient_cost, FlowCompute& flow) {
  const ObjectContext& ctx = group.ctx;
  progress_.set_label(fmt::format("bench {} {} {} {}", ctx.object->name, group.samples.sampler,
                                  set_name(group.set), method));
  refine::RefineOptions ro;
  ro.method = refine::parse_method(method);
  ro.flow = config_.flow;
  ro.mh = config_.mh;
  ro.gradient = config_.gradient;
  ro.seed = refine_seed(config_.seed, ctx.object_index, group.samples.sampler_index);
  ro.threads = options_.threads;
  ro.iterations = method == "gradient" ? config_.gradient_iterations : config_.flow_iterations;
  BenchRow row = base_row(group);
  row.method = method;
  if (method == "mh") {
    ro.iterations = 1000000;  // until the budget stops it
    if (!flow.done) fail("bench", "internal: mh before kl");
    if (config_.mh_match == "cost") {
      ro.budget.max_evaluations = static_cast<std::int64_t>(flow.cost_units);
      row.budget_cost_units = flow.cost_units;
    } else {
      ro.budget.max_wall_s = flow.used.wall_s;
      row.budget_wall_s = flow.used.wall_s;
    }
  }
  const refine::RefineResult r = refine::refine(group.samples.X_OG, classifiers, ctx.scene, ro);
  const Judged after = judge(ctx, r.X_OG);
  row.stable_after = after.successes(ClassifierSet::kS);
  row.success_after = after.successes(group.set);
  if (config_.coverage.enabled) {
    const BenchCoverage& cov = config_.coverage;
    const double cov_angle_rad = angle_rad(cov);
    const std::vector<Pose> ok = after.successful(r.X_OG, group.set);
    row.coverage_after = coverage(group.reference_set, ok, cov.radius_m, cov_angle_rad);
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
    flow = {true, r.used, row.cost_units};
    if (!snapshot_done_ && group.set == ClassifierSet::kS) snapshot(group, r.X_OG, after);
  }
  return row;
}

// The first object's grasps before and after kl (S), once per run.
void BenchRun::snapshot(const RowGroup& group, const std::vector<Pose>& X_after,
                        const Judged& after) {
  const ObjectContext& ctx = group.ctx;
  render_snapshot(*ctx.object, group.samples.X_OG, group.samples.before.stable, config_.snapshots,
                  fs::path(temp_) / "snapshot_before.png");
  render_snapshot(*ctx.object, X_after, after.stable, config_.snapshots,
                  fs::path(temp_) / "snapshot_after.png");
  report_.images.push_back("snapshot_before.png");
  report_.images.push_back("snapshot_after.png");
  notes_.push_back(fmt::format(
      "snapshots: {}, {} grasps of the {} sampler before and after kl (S); green = "
      "stable in the shake test, red = not",
      ctx.object->name,
      std::min<int>(config_.snapshots.grasps, static_cast<int>(group.samples.X_OG.size())),
      group.samples.sampler));
  snapshot_done_ = true;
}

// The configured thresholds the rows fail (notes: the groups that could not be judged).
std::vector<std::string> threshold_failures(const std::vector<BenchRow>& rows,
                                            const BenchThresholds& th,
                                            std::vector<std::string>& notes) {
  std::vector<std::string> failures;
  if (th.min_kl_median_improvement > 0)
    for (const GroupSummary& g : summarize_groups(rows)) {
      if (g.method != "kl" || g.classifiers != "S") continue;
      if (g.relative_improvement.n == 0)  // no object had a success before: nothing to judge
        notes.push_back(
            fmt::format("threshold on kl (S) from {} samples not checked: no object "
                        "with a successful grasp before refinement",
                        g.sampler));
      else if (!(g.relative_improvement.median >= th.min_kl_median_improvement))
        failures.push_back(
            fmt::format("kl (S) from {} samples: median relative improvement {:.3f} < {:.3f}",
                        g.sampler, g.relative_improvement.median, th.min_kl_median_improvement));
    }
  if (th.max_budget_excess >= 0)
    for (const ComputeCheck& c : compute_checks(rows))
      if (c.cost_ratio > 1 + th.max_budget_excess)
        failures.push_back(
            fmt::format("{} on {} ({}, {}): cost {:.4g} is {:.3f} x the flow's (limit {:.2f})",
                        c.method, c.object, c.sampler, c.classifiers, c.cost_units, c.cost_ratio,
                        1 + th.max_budget_excess));
  return failures;
}

// The settings shown at the top of the report, then the notes.
std::vector<std::pair<std::string, std::string>> report_settings(
    const BenchConfig& config, const BenchOptions& options, std::size_t objects, double reference_s,
    const BenchOutcome& outcome, const std::vector<std::string>& notes) {
  const BenchCoverage& cov = config.coverage;
  std::vector<std::pair<std::string, std::string>> settings{
      {"config", options.config_file.empty() ? "(built-in defaults)" : options.config_file},
      {"objects", fmt::format("{} ({} split)", objects, config.objects.split)},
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
  for (const auto& n : notes) settings.emplace_back("note", n);
  return settings;
}

// config.yaml, results.json and .csv, the plots and report.md in the folder `temp`.
void write_report(const std::string& temp, BenchReport& report, bool coverage_enabled) {
  write_file_atomically(fs::path(temp) / "config.yaml", report.config_yaml);
  write_results_json(fs::path(temp) / "results.json", report);
  write_results_csv(fs::path(temp) / "results.csv", report.rows);
  write_plots(fs::path(temp) / "results.json", temp);
  report.images.insert(report.images.begin(), "boxplots.png");
  if (coverage_enabled) report.images.insert(report.images.begin() + 1, "coverage.png");
  write_markdown_report(fs::path(temp) / "report.md", report);
}

BenchOutcome run_into(const std::vector<objects::ObjectModel>& all_objects,
                      const BenchConfig& config, const BenchOptions& options,
                      const std::string& temp) {
  const auto start = Clock::now();
  const std::vector<const objects::ObjectModel*> objects =
      select_objects(all_objects, config.objects);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(options.threads));
  // One LibTorch thread: on 200-grasp chunks its intra-op threads cost more than they give
  // (graspflow perf stability: 0.39 s per 1000 grasps with gradients on 1, 0.59 s on 2).
  learn::set_torch_threads(1);
  BenchRun run(objects, config, options, temp);
  run.run(start);

  BenchOutcome outcome;
  outcome.threshold_failures =
      threshold_failures(run.report().rows, config.thresholds, run.notes());
  outcome.wall_s = seconds_since(start);
  run.report().settings =
      report_settings(config, options, objects.size(), run.reference_s(), outcome, run.notes());
  write_report(temp, run.report(), config.coverage.enabled);
  outcome.report = std::move(run.report());
  return outcome;
}

}  // namespace

BenchOutcome run_benchmark(const std::vector<objects::ObjectModel>& objects,
                           const BenchConfig& config, const BenchOptions& options) {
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
