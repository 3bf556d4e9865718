#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <tuple>

#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/rng.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/learn/train.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/render/render.h"

namespace graspflow::learn {
namespace {

// Random stream ids of this file (Rng(seed, {stream, ...})).
constexpr std::uint64_t kMiningStream = 0x6d696e65;   // "mine"
constexpr std::uint64_t kPaddingStream = 0x706164;    // "pad"
constexpr std::uint64_t kFarMiningStream = 0x666172;  // "far"

// Objects held out for validation: the last `per_category` train instances of each category,
// by name order.
std::vector<bool> validation_objects(const std::vector<objects::ObjectModel>& objects,
                                     int per_category) {
  std::map<std::string, std::vector<std::size_t>> by_category;
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (objects[i].split == "train") by_category[objects[i].category].push_back(i);
  std::vector<bool> held_out(objects.size(), false);
  for (auto& [category, indices] : by_category) {
    std::sort(indices.begin(), indices.end(),
              [&](std::size_t a, std::size_t b) { return objects[a].name < objects[b].name; });
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(per_category),
                                                indices.size() > 0 ? indices.size() - 1 : 0);
    for (std::size_t k = 0; k < n; ++k) held_out[indices[indices.size() - 1 - k]] = true;
  }
  return held_out;
}

void require_both_classes(std::size_t rows, std::size_t positives, const std::string& what,
                          const std::filesystem::path& dir) {
  if (rows == 0) fail(dir.string(), "the {} set is empty", what);
  if (positives == 0 || positives == rows)
    fail(dir.string(), "the {} set has a single class ({} of {} grasps held): cannot train", what,
         positives, rows);
}

}  // namespace

std::vector<Vec3> observe_cloud(const objects::ObjectModel& object, const CloudConfig& config,
                                int c, render::OffscreenRenderer* renderer) {
  render::ObservationConfig observation = config.observation;
  observation.seed += static_cast<std::uint64_t>(c);
  observation.azimuth_offset_deg =
      std::fmod(observation.azimuth_offset_deg + c * config.azimuth_step_deg, 360.0);
  // Thin objects (scissors, forks) can give fewer fused points than the model takes: then every
  // point is kept and seeded repeats fill the cloud (GraspNet's padding).
  const render::Observation fused = render::observe_fused(object, observation, renderer);
  const auto count = static_cast<std::size_t>(observation.points);
  std::vector<Vec3> cloud;
  if (fused.points.size() >= count) {
    for (std::size_t i : render::farthest_point_sample(fused.points, count, observation.seed))
      cloud.push_back(fused.points[i]);
  } else {
    cloud = fused.points;
    Rng rng(observation.seed, {kPaddingStream});
    while (cloud.size() < count) cloud.push_back(fused.points[rng.below(fused.points.size())]);
  }
  return cloud;
}

TrainingData load_training_data(const std::filesystem::path& shards_dir,
                                std::vector<objects::ObjectModel> objects,
                                const TrainConfig& config, const LoadOptions& options) {
  validate_config(config);
  std::map<std::string, std::int32_t> index_of;
  for (std::size_t i = 0; i < objects.size(); ++i)
    index_of[objects[i].name] = static_cast<std::int32_t>(i);
  const std::vector<bool> held_out = validation_objects(objects, options.validation_per_category);
  std::vector<bool> unseen(objects.size());  // (the objects are moved into the data below)
  for (std::size_t i = 0; i < objects.size(); ++i) unseen[i] = objects[i].split == "unseen";
  const std::vector<std::filesystem::path> shards = dataset::list_shards(shards_dir);

  // The object (index into `objects`) of a shard row, or -1 for a row this load leaves out.
  auto object_of = [&](const std::filesystem::path& path, const dataset::ShardContents& shard,
                       const sim::GraspRecord& r) -> std::int32_t {
    if (r.object_index < 0 || static_cast<std::size_t>(r.object_index) >= shard.object_names.size())
      fail(path.string(), "object_index {} outside the shard's {} objects", r.object_index,
           shard.object_names.size());
    const std::string& name = shard.object_names[static_cast<std::size_t>(r.object_index)];
    const auto it = index_of.find(name);
    if (it == index_of.end())
      fail(path.string(), "object '{}' is not in the object set given (--objects)", name);
    if (unseen[static_cast<std::size_t>(it->second)] != options.unseen_only) return -1;
    if (options.positives_only && r.result.outcome != sim::Outcome::kHeld) return -1;
    return it->second;
  };
  auto is_validation = [&](std::int32_t o) {
    return options.unseen_only || held_out[static_cast<std::size_t>(o)];
  };

  // Pass 1: the objects with data (only they are kept, renumbered, and get clouds), and the
  // counts that must be right before hours of mining (and give the mining's progress).
  std::vector<bool> used(objects.size(), false);
  std::size_t training_rows = 0, training_positives = 0, validation_rows = 0;
  for (const auto& path : shards) {
    const dataset::ShardContents shard = dataset::read_shard(path);
    for (const sim::GraspRecord& r : shard.records) {
      const std::int32_t o = object_of(path, shard, r);
      if (o < 0) continue;
      used[static_cast<std::size_t>(o)] = true;
      if (is_validation(o)) {
        ++validation_rows;
      } else {
        ++training_rows;
        training_positives += r.result.outcome == sim::Outcome::kHeld;
      }
    }
  }
  if (options.unseen_only) {
    if (validation_rows == 0) fail(shards_dir.string(), "no grasp on an unseen object");
  } else if (options.positives_only) {
    if (training_rows == 0) fail(shards_dir.string(), "no held grasp on a training object");
  } else {
    require_both_classes(training_rows, training_positives, "training", shards_dir);
  }
  TrainingData data;
  data.train = SampleStore(config.seed, options.memory_limit);
  data.shards_description = fmt::format("{} ({} shards)", shards_dir.string(), shards.size());
  std::vector<std::int32_t> new_index(objects.size(), -1);
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (used[i]) {
      new_index[i] = static_cast<std::int32_t>(data.objects.size());
      data.objects.push_back(std::move(objects[i]));
    }

  // Pass 2: the samples; the mining of each object's training positives once its rows are read
  // (a dataset's rows come object by object), kept apart and added after the rows, so that the
  // training set's order is rows, then mined grasps by object.
  std::optional<sim::Labeler> labeler;
  if (options.mine_with) labeler.emplace(data.objects, *options.mine_with);
  Progress progress("mining", training_positives * mined_per_positive(config.stability),
                    options.progress && options.mine_with);
  SampleStore mined(config.seed + 1, options.memory_limit);
  std::vector<Sample> object_rows;  // the training rows of the current object
  std::uint64_t object_first = 0;   // the index of object_rows[0] in data.train
  auto mine_object = [&] {
    const auto start = std::chrono::steady_clock::now();
    if (labeler && !object_rows.empty())
      for (const Sample& s :
           mine_samples(object_rows, object_first, data.objects, *labeler, config, progress))
        mined.add(s);
    data.mining_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    object_rows.clear();
    object_first = data.train.size();
  };
  for (const auto& path : shards) {
    const dataset::ShardContents shard = dataset::read_shard(path);
    for (const sim::GraspRecord& r : shard.records) {
      const std::int32_t o = object_of(path, shard, r);
      if (o < 0) continue;
      Sample s;
      s.X_OG = r.X_OG;
      s.object = new_index[static_cast<std::size_t>(o)];
      s.label = r.result.outcome == sim::Outcome::kHeld;
      s.has_aux = s.label != 0;  // a positive's correction is zero
      if (is_validation(o)) {
        data.validation.push_back(s);
        continue;
      }
      if (!object_rows.empty() && object_rows.front().object != s.object) mine_object();
      object_rows.push_back(s);
      data.train.add(s);
    }
  }
  mine_object();
  progress.finish();
  data.mined = mined.size();
  data.train.add_all(mined);

  Progress clouds("clouds", data.objects.size(), options.progress);
  for (const objects::ObjectModel& object : data.objects) {
    render::RenderSceneOptions scene;
    scene.max_width = config.clouds.observation.width;
    scene.max_height = config.clouds.observation.height;
    render::OffscreenRenderer renderer(object, scene);
    auto& object_clouds = data.clouds.emplace_back();
    for (int c = 0; c < config.clouds.clouds; ++c)
      object_clouds.push_back(observe_cloud(object, config.clouds, c, &renderer));
    clouds.add();
  }
  clouds.finish();
  return data;
}

std::vector<Sample> far_samples(const Sample& source, const objects::ObjectModel& object,
                                const FarMiningConfig& config, Rng& rng) {
  for (const auto& [lo, hi, what] :
       {std::tuple{config.beyond_min_m, config.beyond_max_m, "beyond"},
        std::tuple{config.inside_min_m, config.inside_max_m, "inside"}})
    if (lo > hi)
      fail("stability.far_mining", "{}_min_m {} exceeds {}_max_m {}", what, lo, what, hi);
  std::vector<Sample> out;
  auto add = [&](const Pose& X_OG) {
    Sample& s = out.emplace_back();
    s.object = source.object;
    s.X_OG = X_OG;
  };
  for (int k = 0; k < config.large_per_positive; ++k) {
    Pose X = source.X_OG;
    X.linear() = rng.rotation().toRotationMatrix() * X.linear();
    X.translation() += rng.normal3() * config.large_sigma_translation_m;
    add(X);
  }
  const Eigen::AlignedBox3d box = object.bounds();
  const double radius = 0.5 * box.diagonal().norm();
  for (int k = 0; k < config.beyond_per_positive; ++k) {
    // The hand keeps its orientation; its TCP leaves the bounding sphere in a random direction.
    const Pose& X0 = source.X_OG;
    const Vec3 tcp = X0 * Vec3(0, 0, grasp_frame::kTcpZ);
    const Vec3 direction = rng.normal3().normalized();
    const Vec3 target =
        box.center() + direction * (radius + rng.uniform(config.beyond_min_m, config.beyond_max_m));
    Pose X = X0;
    X.translation() += target - tcp;
    add(X);
  }
  for (int k = 0; k < config.inside_per_positive; ++k) {
    Pose X = source.X_OG;
    X.translation() +=
        X.linear().col(2) * rng.uniform(config.inside_min_m, config.inside_max_m);  // approach
    add(X);
  }
  return out;
}

std::size_t mined_per_positive(const StabilityTrainConfig& c) {
  const FarMiningConfig& far = c.far_mining;
  return static_cast<std::size_t>(c.positive_mining.per_positive + c.negative_mining.per_positive +
                                  far.large_per_positive + far.beyond_per_positive +
                                  far.inside_per_positive);
}

std::vector<Sample> mine_samples(std::span<const Sample> sources, std::uint64_t first_index,
                                 const std::vector<objects::ObjectModel>& objects,
                                 sim::Labeler& labeler, const TrainConfig& config,
                                 Progress& progress) {
  const StabilityTrainConfig& st = config.stability;
  // Grouped by object for label_poses().
  std::map<std::int32_t, std::vector<Sample>> mined;
  for (std::size_t k = 0; k < sources.size(); ++k) {
    const Sample& source = sources[k];
    if (!source.label) continue;
    const std::uint64_t i = first_index + k;
    Rng rng(config.seed, {kMiningStream, i});
    auto& of_object = mined[source.object];
    for (const MiningConfig* m : {&st.positive_mining, &st.negative_mining})
      for (int j = 0; j < m->per_positive; ++j) {
        refine::Tangent xi;
        xi.head<3>() = rng.normal3() * m->sigma_translation_m;
        xi.tail<3>() = rng.normal3() * m->sigma_rotation_rad;
        Sample s;
        s.object = source.object;
        s.X_OG = refine::retract(source.X_OG, xi);
        // The step back: t - v, then R' exp(-phi) = R; v expressed in the new grasp frame.
        s.has_aux = true;
        s.aux_target.head<3>() =
            -(s.X_OG.linear().transpose() * xi.head<3>()) / st.coordinate_scale_m;
        s.aux_target.tail<3>() = -xi.tail<3>();
        of_object.push_back(s);
      }
    // Far grasps from their own stream: adding them leaves the near perturbations unchanged.
    Rng far_rng(config.seed, {kFarMiningStream, i});
    for (const Sample& s : far_samples(source, objects[static_cast<std::size_t>(source.object)],
                                       st.far_mining, far_rng))
      of_object.push_back(s);
  }
  std::vector<Sample> out;
  for (auto& [object, samples] : mined) {
    std::vector<Pose> poses;
    for (const Sample& s : samples) poses.push_back(s.X_OG);
    const std::vector<sim::GraspRecord> records =
        labeler.label_poses(object, poses, sim::count_outcomes(progress));
    for (std::size_t k = 0; k < records.size(); ++k) {
      samples[k].label = records[k].result.outcome == sim::Outcome::kHeld;
      out.push_back(samples[k]);
    }
  }
  return out;
}

}  // namespace graspflow::learn
