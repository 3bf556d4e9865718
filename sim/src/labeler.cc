#include "graspflow/sim/labeler.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "graspflow/core/error.h"
#include "graspflow/sim/grasp_checks.h"

namespace graspflow::sim {

struct Labeler::ObjectContext {
  ObjectContext(const objects::ObjectModel& object, const LabelConfig& config)
      : world(object, config.world),
        checker(world),
        candidates(world.object(), config.candidates) {}
  World world;
  GraspChecker checker;
  CandidateGenerator candidates;
};

Labeler::Labeler(std::vector<objects::ObjectModel> objects, LabelConfig config)
    : objects_(std::move(objects)), config_(std::move(config)), shake_(config_.shake) {
  validate_config(config_);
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
                                              const std::function<void()>& on_done) {
  if (first > last || last > total_grasps())
    fail("Labeler::label_range", "range [{}, {}) outside the run's {} grasps", first, last,
         total_grasps());
  return run(-1, first, last, nullptr, on_done);
}

std::vector<GraspRecord> Labeler::label_poses(int object_index, const std::vector<Pose>& X_OG,
                                              const std::function<void()>& on_done) {
  if (object_index < 0 || object_index >= static_cast<int>(objects_.size()))
    fail("Labeler::label_poses", "object index {} out of range", object_index);
  return run(object_index, 0, X_OG.size(), &X_OG, on_done);
}

std::vector<GraspRecord> Labeler::run(int given_object, std::uint64_t first, std::uint64_t last,
                                      const std::vector<Pose>* given,
                                      const std::function<void()>& on_done) {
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
      record.result = label_grasp(ctx.checker, shake_, *worker.data, record.X_OG);
      if (on_done) on_done();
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

}  // namespace graspflow::sim
