#include "graspflow/sim/labeler.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/sim/grasp_checks.h"

namespace graspflow::sim {

LabelConfig acronym_label_config() {
  LabelConfig config;
  config.robust.replicas = 5;
  config.robust.position_sigma_m = {0.0025, 0.0025, 0.0025};
  config.robust.rotation_sigma_rad = 0.01;
  config.robust.com_sigma_m = 0.01;
  config.robust.friction_sigma = 0;
  config.robust.success_threshold = 0.5;
  return config;
}

struct Labeler::ObjectContext {
  ObjectContext(const objects::ObjectModel& object, const LabelConfig& config)
      : world(object, config.world),
        checker(world),
        candidates(world.object(), config.candidates) {}
  World world;
  GraspChecker checker;
  CandidateGenerator candidates;
};

namespace {

// The whole config checked before the members built from its sections, so that a bad value is
// named by its full path (shake.translation_time_s), not by the section's own check.
LabelConfig validated(LabelConfig config) {
  validate_config(config);
  return config;
}

}  // namespace

Labeler::Labeler(std::vector<objects::ObjectModel> objects, LabelConfig config)
    : objects_(std::move(objects)), config_(validated(std::move(config))), shake_(config_.shake) {
  if (objects_.empty()) fail("Labeler", "no objects to label");
  contexts_.resize(objects_.size());
}

Labeler::~Labeler() = default;

std::uint64_t Labeler::total_grasps() const {
  return objects_.size() * static_cast<std::uint64_t>(config_.grasps_per_object);
}

Labeler::ObjectContext& Labeler::context(int object_index) {
  auto& slot = contexts_[static_cast<std::size_t>(object_index)];
  if (!slot)
    slot =
        std::make_unique<ObjectContext>(objects_[static_cast<std::size_t>(object_index)], config_);
  return *slot;
}

void Labeler::keep_only(int first_object, int last_object) {
  for (int k = 0; k < static_cast<int>(contexts_.size()); ++k)
    if (k < first_object || k > last_object) contexts_[static_cast<std::size_t>(k)].reset();
}

std::vector<GraspRecord> Labeler::label_range(std::uint64_t first, std::uint64_t last,
                                              const OnLabeled& on_done) {
  if (first > last || last > total_grasps())
    fail("Labeler::label_range", "range [{}, {}) outside the run's {} grasps", first, last,
         total_grasps());
  return run(-1, first, last, nullptr, on_done);
}

std::vector<GraspRecord> Labeler::label_poses(int object_index, const std::vector<Pose>& X_OG,
                                              const OnLabeled& on_done) {
  if (object_index < 0 || object_index >= static_cast<int>(objects_.size()))
    fail("Labeler::label_poses", "object index {} out of range", object_index);
  return run(object_index, 0, X_OG.size(), &X_OG, on_done);
}

std::vector<GraspRecord> Labeler::run(int given_object, std::uint64_t first, std::uint64_t last,
                                      const std::vector<Pose>* given, const OnLabeled& on_done) {
  const std::uint64_t per_object = static_cast<std::uint64_t>(config_.grasps_per_object);
  auto object_of = [&](std::uint64_t g) {
    return given ? given_object : static_cast<int>(g / per_object);
  };
  std::vector<GraspRecord> records(last - first);
  if (records.empty()) return records;
  // Compile the range's objects up front (MuJoCo's compiler is serial anyway).
  const int first_object = object_of(first), last_object = object_of(last - 1);
  keep_only(first_object, last_object);
  for (int k = first_object; k <= last_object; ++k) context(k);

  struct Worker {
    int object = -1;
    std::unique_ptr<WorldData> data;
  };
  tbb::enumerable_thread_specific<Worker> workers;
  tbb::parallel_for(tbb::blocked_range<std::uint64_t>(first, last, 8), [&](const auto& range) {
    Worker& worker = workers.local();
    for (std::uint64_t g = range.begin(); g != range.end(); ++g) {
      const int k = object_of(g);
      ObjectContext& ctx = *contexts_[static_cast<std::size_t>(k)];
      if (worker.object != k) {
        worker.data = std::make_unique<WorldData>(ctx.world);
        worker.object = k;
      }
      GraspRecord& record = records[g - first];
      record.object_index = k;
      if (given) {
        record.grasp_index = static_cast<std::int64_t>(g);
        record.X_OG = (*given)[g];
        record.source = CandidateSource::kGiven;
      } else {
        record.grasp_index = static_cast<std::int64_t>(g % per_object);
        const Candidate candidate =
            ctx.candidates.candidate(config_.seed, static_cast<std::uint64_t>(k), g % per_object);
        record.X_OG = candidate.X_OG;
        record.source = candidate.source;
      }
      const RobustLabel label =
          label_grasp_robust(ctx.checker, shake_, config_.robust, *worker.data, record.X_OG,
                             {config_.seed, static_cast<std::uint64_t>(k),
                              static_cast<std::uint64_t>(record.grasp_index)});
      record.result = label.result;
      record.replica_successes = label.successes;
      record.replica_trials = label.trials;
      record.shake_tests = label.shake_tests;
      record.mj_steps = label.steps;
      if (on_done) on_done(record);
    }
  });
  return records;
}

TrialResult label_grasp(const GraspChecker& checker, const ShakeTest& test, WorldData& data,
                        const Pose& X_OG, TrialObserver* observer) {
  switch (checker.check(X_OG)) {
    case GeometricVerdict::kCollision:
      return TrialResult{.outcome = Outcome::kCollision};
    case GeometricVerdict::kEmpty:
      return TrialResult{.outcome = Outcome::kEmpty};
    case GeometricVerdict::kClear:
      break;
  }
  return test.run(data, X_OG, observer);
}

ReplicaPerturbation replica_perturbation(const RobustConfig& robust, const GraspStream& stream,
                                         int replica) {
  ReplicaPerturbation p;
  if (replica == 0) return p;
  // Always the same ten draws, in this order, whichever sigmas are zero: switching one noise
  // on or off leaves the others' values as they were.
  Rng rng(stream.seed, {stream.object_index, stream.grasp_index,
                        static_cast<std::uint64_t>(replica), kReplicaStream});
  Vec3 t;
  for (int j = 0; j < 3; ++j)
    t[j] = robust.position_sigma_m[static_cast<std::size_t>(j)] * rng.normal();
  const Vec3 w = robust.rotation_sigma_rad * rng.normal3();
  const Vec3 c = robust.com_sigma_m * rng.normal3();
  const double f = rng.normal();
  p.X_GGr.translation() = t;
  if (w.norm() > 0) p.X_GGr.linear() = Eigen::AngleAxisd(w.norm(), w / w.norm()).toRotationMatrix();
  p.com_offset_O = c;
  p.friction_scale = robust.friction_sigma > 0 ? std::exp(robust.friction_sigma * f) : 1.0;
  return p;
}

RobustLabel label_grasp_robust(const GraspChecker& checker, const ShakeTest& test,
                               const RobustConfig& robust, WorldData& data, const Pose& X_OG,
                               const GraspStream& stream, TrialObserver* observer) {
  RobustLabel label;
  // One prefilter per grasp: the nominal pose's checks decide it without replicas.
  switch (checker.check(X_OG)) {
    case GeometricVerdict::kCollision:
      label.result = label.nominal = TrialResult{.outcome = Outcome::kCollision};
      return label;
    case GeometricVerdict::kEmpty:
      label.result = label.nominal = TrialResult{.outcome = Outcome::kEmpty};
      return label;
    case GeometricVerdict::kClear:
      break;
  }
  const int K = robust.replicas;
  // Held iff successes / K >= threshold, i.e. successes >= need (the small slack absorbs the
  // rounding of threshold * K: 0.7 * 10 is 7.000000000000001).
  const int need = std::max(1, static_cast<int>(std::ceil(robust.success_threshold * K - 1e-9)));
  for (int r = 0; r < K; ++r) {
    TrialResult trial;
    if (r == 0) {
      data.set_object_perturbation(Vec3::Zero(), 1.0);
      trial = test.run(data, X_OG, observer);
      label.nominal = trial;
      ++label.shake_tests;
    } else {
      const ReplicaPerturbation p = replica_perturbation(robust, stream, r);
      const Pose X_OGr = X_OG * p.X_GGr;
      switch (checker.check(X_OGr)) {
        case GeometricVerdict::kCollision:
          trial.outcome = Outcome::kCollision;
          break;
        case GeometricVerdict::kEmpty:
          trial.outcome = Outcome::kEmpty;
          break;
        case GeometricVerdict::kClear:
          data.set_object_perturbation(p.com_offset_O, p.friction_scale);
          trial = test.run(data, X_OGr);
          ++label.shake_tests;
          break;
      }
    }
    ++label.trials;
    label.steps += trial.steps;
    label.successes += trial.held();
    label.replica_outcomes.push_back(trial.outcome);
    if (robust.stop_when_decided) {
      const int left = K - label.trials;
      if (label.successes >= need || label.successes + left < need) break;
    }
  }
  data.set_object_perturbation(Vec3::Zero(), 1.0);
  const bool held = label.successes >= need;
  label.result = label.nominal;
  if (held)
    label.result.outcome = Outcome::kHeld;
  else if (label.nominal.held())
    label.result.outcome = Outcome::kDropped;
  return label;
}

Labeler::OnLabeled count_outcomes(Progress& progress) {
  std::vector<std::string> names;
  for (int k = 0; k < kOutcomeCount; ++k) names.emplace_back(outcome_name(static_cast<Outcome>(k)));
  progress.set_tallies(std::move(names));
  return [&progress](const GraspRecord& record) {
    progress.add_to(static_cast<std::size_t>(record.result.outcome));
  };
}

}  // namespace graspflow::sim
