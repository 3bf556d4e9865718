// graspflow train stability|vae, evaluate stability|vae and perf stability: the bodies, which run
// LibTorch (graspflow-learn only; the options are in cmd_train.cc).
#include <fmt/format.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "command_config.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/child_process.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/provenance.h"
#include "graspflow/core/rng.h"
#include "graspflow/core/version.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/learn/metrics.h"
#include "graspflow/learn/models.h"
#include "graspflow/learn/train.h"
#include "graspflow/objects/grasp_frame.h"
#include "learn_commands.h"

namespace graspflow::cli {
namespace {

CommandConfig<learn::TrainConfig> train_config(const TrainArgs& a) {
  CommandConfig<learn::TrainConfig> given(a.config);
  if (a.seed) {
    given->seed = *a.seed;
    given.set_by("seed", "--seed");
  }
  if (a.epochs) {
    given->stability.epochs = given->vae.epochs = *a.epochs;
    given.set_by("stability.epochs", "--epochs");
    given.set_by("vae.epochs", "--epochs");
  }
  given.check();
  return given;
}

std::string provenance(const char* model, const learn::TrainConfig& config,
                       const learn::TrainingData& data, const TrainArgs& a, std::size_t mined) {
  return fmt::format(
      "model: {}\nseed: {}\nshards: {}\nobjects: {}\ntraining_grasps: {}\nvalidation_grasps: "
      "{}\nmined_grasps: {}\nversions: {}\nconfig: |\n  {}\n",
      model, config.seed, data.shards_description, a.objects.dir, data.train.size(),
      data.validation.size(), mined, core_versions_summary(), [&] {
        std::string y = config_to_yaml(config), out;
        for (char ch : y) out += ch == '\n' ? std::string("\n  ") : std::string(1, ch);
        return out;
      }());
}

void print_summary(const char* model, const std::vector<learn::EpochLog>& log,
                   const std::string& out, double load_s, double mine_s, double train_s) {
  const learn::EpochLog& last = log.back();
  if (std::string(model) == "vae")
    std::printf(
        "trained vae: %zu epochs; last: loss %.4f (reconstruction %.4f m, kl %.3f), validation "
        "loss %.4f\n",
        log.size(), last.train_loss, last.train_reconstruction_m, last.train_kl,
        last.validation_loss);
  else
    std::printf("trained stability: %zu epochs; last: loss %.4f, validation AUC %.4f, AP %.4f\n",
                log.size(), last.train_loss, last.validation_auc, last.validation_ap);
  std::printf("time: data and clouds %.1f s, mining (simulation) %.1f s, training %.1f s\n", load_s,
              mine_s, train_s);
  std::printf("model: %s (log: %s.log.csv)\n", out.c_str(), out.c_str());
}

// The labeling protocol a dataset was made with (mined and sampled grasps are judged the same).
sim::LabelConfig shards_label_config(const std::string& dir) {
  // Only the root attribute: reading the whole shard for it would load every record.
  const auto first = dataset::list_shards(dir).front();
  const h5::File file = h5::File::open_read(first);
  sim::LabelConfig config;
  load_config_text(h5::attr_string(file.root(), "config"), first.string() + ":config", config);
  return config;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

void run_train(const std::string& model, const TrainArgs& a) {
  // The data and the model check the config against what they find (stability.neighbours
  // against the cloud's points): naming_fields names the file or flag of such a field.
  const CommandConfig<learn::TrainConfig> given = train_config(a);
  const learn::TrainConfig& config = given.value();
  if (a.out.empty()) fail("train", "give --out MODEL.pt");
  learn::TrainOptions options;
  options.out = a.out;
  options.log_csv = a.log;
  options.threads = a.threads;
  options.progress = !a.quiet;
  learn::check_train_outputs(options);  // before hours of work, not after
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(a.threads));
  auto t0 = std::chrono::steady_clock::now();
  const bool vae = model == "vae";
  learn::LoadOptions load;
  load.validation_per_category =
      vae ? config.vae.validation_per_category : config.stability.validation_per_category;
  load.positives_only = vae;
  if (!vae) load.mine_with = shards_label_config(a.shards);
  load.progress = !a.quiet;
  learn::TrainingData data;
  given.naming_fields(
      [&] { data = learn::load_training_data(a.shards, load_objects(a.objects), config, load); });
  const double mine_s = data.mining_s, load_s = seconds_since(t0) - mine_s;
  const std::size_t mined = data.mined;
  std::printf("data: %zu objects, %zu training grasps (%zu mined%s), %zu validation grasps\n",
              data.objects.size(), data.train.size(), mined,
              data.train.on_disk() ? "; on disk, streamed" : "", data.validation.size());
  t0 = std::chrono::steady_clock::now();
  const std::string prov = provenance(model.c_str(), config, data, a, mined);
  std::vector<learn::EpochLog> log;
  given.naming_fields([&] {
    log = vae ? learn::train_vae(data, config, prov, options)
              : learn::train_stability(data, config, prov, options);
  });
  print_summary(model.c_str(), log, a.out, load_s, mine_s, seconds_since(t0));
}

namespace {

// One group of evaluated grasps: scores, labels and their calibration.
struct EvaluatedGroup {
  std::string name, meaning;
  std::vector<double> logits;
  std::vector<std::int8_t> labels;
};

// JSON has no NaN: undefined figures are null.
nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}
double number_of(const nlohmann::ordered_json& v) {
  return v.is_null() ? std::nan("") : v.get<double>();
}

nlohmann::ordered_json group_json(const EvaluatedGroup& g, int bins) {
  std::vector<double> p;
  for (double d : g.logits) p.push_back(1.0 / (1.0 + std::exp(-d)));
  const auto calibration = learn::reliability_bins(p, g.labels, bins);
  nlohmann::ordered_json j;
  j["name"] = g.name;
  j["meaning"] = g.meaning;
  j["grasps"] = g.labels.size();
  j["held"] = std::count(g.labels.begin(), g.labels.end(), 1);
  j["roc_auc"] = number(learn::roc_auc(g.logits, g.labels));
  j["average_precision"] = number(learn::average_precision(g.logits, g.labels));
  j["expected_calibration_error"] = number(learn::expected_calibration_error(calibration));
  j["bins"] = nlohmann::ordered_json::array();
  for (const learn::CalibrationBin& b : calibration)
    j["bins"].push_back({{"lower", b.lower},
                         {"upper", b.upper},
                         {"count", b.count},
                         {"mean_probability", number(b.mean_probability)},
                         {"positive_rate", number(b.positive_rate)}});
  return j;
}

// a.out/stability_calibration.json (schema graspflow.calibration, docs/output-formats.md) and
// its reliability diagram a.out/stability_reliability.png, each written atomically.
void write_calibration(const EvaluateArgs& a, const learn::TrainConfig& config,
                       const nlohmann::ordered_json& groups,
                       const nlohmann::ordered_json& per_object) {
  const std::filesystem::path dir(a.out);
  require_writable_dir(dir, true);
  nlohmann::ordered_json j;
  j["schema"] = "graspflow.calibration";
  j["schema_version"] = 1;
  j["model"] = a.model;
  j["shards"] = a.shards;
  j["objects"] = a.objects.dir;
  j["seed"] = config.seed;
  j["versions"] = core_versions_summary();
  j["config"] = config_to_yaml(config);
  j["groups"] = groups;
  j["per_object"] = per_object;
  const std::filesystem::path json = dir / "stability_calibration.json";
  const std::filesystem::path png = dir / "stability_reliability.png";
  write_file_atomically(json, j.dump(2) + "\n");
  run_python_script("evaluate stability", GRASPFLOW_CALIBRATION_SCRIPT,
                    {json.string(), png.string()});
  std::printf("calibration: %s, %s\n", json.c_str(), png.c_str());
}

// The stability model on the unseen objects: ranking and calibration on the dataset's grasps,
// and on grasps mined around their positives exactly as training mines (near perturbations and
// far-away grasps), labeled by the shake test. Prints a table; with `out`, writes
// out/stability_calibration.json and out/stability_reliability.png.
void evaluate_stability(const learn::TrainingData& data, const learn::TrainConfig& config,
                        const EvaluateArgs& a) {
  const learn::StabilityModel m = learn::StabilityModel::load(a.model);
  // The dataset's grasps, then those mined around them.
  std::vector<learn::Sample> samples = data.validation;
  const std::size_t dataset_size = samples.size();
  {
    sim::Labeler labeler(data.objects, shards_label_config(a.shards));
    const auto positives = std::count_if(samples.begin(), samples.end(),
                                         [](const learn::Sample& s) { return s.label != 0; });
    Progress progress(
        "mining", static_cast<std::size_t>(positives) * learn::mined_per_positive(config.stability),
        !a.quiet);
    for (const learn::Sample& s :
         learn::mine_samples(data.validation, 0, data.objects, labeler, config, progress))
      samples.push_back(s);
    progress.finish();
  }

  EvaluatedGroup dataset{"dataset", "the shards' grasps on the unseen objects", {}, {}};
  EvaluatedGroup near{"near",
                      "small and large perturbations of their held grasps (training's "
                      "positive and negative mining)",
                      {},
                      {}};
  EvaluatedGroup far{
      "far", "far-away grasps around their held grasps (training's far mining)", {}, {}};
  nlohmann::ordered_json per_object = nlohmann::ordered_json::array();
  std::printf("%-14s %7s %7s %7s %7s\n", "object", "grasps", "held", "AUC", "AP");
  for (std::size_t o = 0; o < data.objects.size(); ++o) {
    std::vector<Pose> X;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (static_cast<std::size_t>(samples[i].object) == o) {
        X.push_back(samples[i].X_OG);
        index.push_back(i);
      }
    std::vector<double> logit(X.size());
    m.evaluate(data.clouds[o][0], X, logit, {});
    std::vector<double> object_logits;
    std::vector<std::int8_t> object_labels;
    for (std::size_t k = 0; k < X.size(); ++k) {
      const learn::Sample& s = samples[index[k]];
      // Mined grasps come after the dataset's; of them, the far ones have no auxiliary target.
      EvaluatedGroup& g = index[k] < dataset_size ? dataset : s.has_aux ? near : far;
      g.logits.push_back(logit[k]);
      g.labels.push_back(s.label);
      if (index[k] < dataset_size) {
        object_logits.push_back(logit[k]);
        object_labels.push_back(s.label);
      }
    }
    const double auc = learn::roc_auc(object_logits, object_labels);
    const double ap = learn::average_precision(object_logits, object_labels);
    const auto held = std::count(object_labels.begin(), object_labels.end(), 1);
    std::printf("%-14s %7zu %7ld %7.3f %7.3f\n", data.objects[o].name.c_str(), object_labels.size(),
                held, auc, ap);
    per_object.push_back({{"object", data.objects[o].name},
                          {"grasps", object_labels.size()},
                          {"held", held},
                          {"roc_auc", number(auc)},
                          {"average_precision", number(ap)}});
  }
  nlohmann::ordered_json groups = nlohmann::ordered_json::array();
  std::printf("\n%-8s %7s %7s %7s %7s %7s   (unseen objects)\n", "grasps", "count", "held", "AUC",
              "AP", "ECE");
  for (const EvaluatedGroup* g : {&dataset, &near, &far}) {
    groups.push_back(group_json(*g, a.bins));
    const auto& j = groups.back();
    std::printf("%-8s %7zu %6.1f%% %7.3f %7.3f %7.3f\n", g->name.c_str(), g->labels.size(),
                100.0 * j["held"].get<double>() / std::max<std::size_t>(g->labels.size(), 1),
                number_of(j["roc_auc"]), number_of(j["average_precision"]),
                number_of(j["expected_calibration_error"]));
  }
  std::printf(
      "unseen objects: %zu grasps, ROC-AUC %.4f, average precision %.4f (base rate %.3f), "
      "expected calibration error %.4f\n",
      dataset.labels.size(), learn::roc_auc(dataset.logits, dataset.labels),
      learn::average_precision(dataset.logits, dataset.labels),
      static_cast<double>(std::count(dataset.labels.begin(), dataset.labels.end(), 1)) /
          static_cast<double>(std::max<std::size_t>(dataset.labels.size(), 1)),
      number_of(groups[0]["expected_calibration_error"]));
  if (!a.out.empty()) write_calibration(a, config, groups, per_object);
}

}  // namespace

void run_evaluate(const std::string& model, const EvaluateArgs& a) {
  const CommandConfig<learn::TrainConfig> given(a.config);  // its clouds settings
  const learn::TrainConfig& config = given.check();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(a.threads));
  learn::set_torch_threads(a.threads);
  learn::LoadOptions load;
  load.unseen_only = true;
  load.positives_only = model == "vae";
  load.progress = !a.quiet;
  learn::TrainingData data;
  given.naming_fields(
      [&] { data = learn::load_training_data(a.shards, load_objects(a.objects), config, load); });
  if (model == "stability") {
    evaluate_stability(data, config, a);
    return;
  }
  // VAE: samples on each unseen object judged by the shake test (with what became of the
  // others), and their coverage of the object's held grasps (a held grasp is covered when a
  // sample's pad centre is within coverage_m of its pad centre); per object and per category.
  const learn::VaeModel m = learn::VaeModel::load(a.model);
  sim::Labeler labeler(data.objects, shards_label_config(a.shards));
  auto tcp = [](const Pose& X) { return X * Vec3(0, 0, grasp_frame::kTcpZ); };
  struct Tally {
    std::size_t samples = 0, positives = 0, covered = 0;
    std::array<std::size_t, sim::kOutcomeCount> outcomes{};
  };
  auto print_row = [](const std::string& name, const Tally& t) {
    auto share = [&](sim::Outcome o) {
      return 100.0 * static_cast<double>(t.outcomes[static_cast<std::size_t>(o)]) /
             static_cast<double>(std::max<std::size_t>(t.samples, 1));
    };
    std::printf("%-14s %7zu %6.1f%% %8.1f%% %8.1f%% %8.1f%% %8.1f%%\n", name.c_str(), t.samples,
                share(sim::Outcome::kHeld), share(sim::Outcome::kDropped),
                share(sim::Outcome::kCollision), share(sim::Outcome::kEmpty),
                t.positives ? 100.0 * static_cast<double>(t.covered) / t.positives : std::nan(""));
  };
  std::map<std::string, Tally> by_category;
  Tally all;
  std::printf("%-14s %7s %7s %9s %9s %9s %9s\n", "object", "samples", "held", "dropped",
              "collision", "empty", "coverage");
  for (std::size_t o = 0; o < data.objects.size(); ++o) {
    const std::vector<Pose> X =
        m.sample(data.clouds[o][0], static_cast<std::size_t>(a.samples), a.seed, o);
    Tally t;
    t.samples = X.size();
    for (const sim::GraspRecord& r : labeler.label_poses(static_cast<int>(o), X))
      ++t.outcomes[static_cast<std::size_t>(r.result.outcome)];
    for (const learn::Sample& s : data.validation) {
      if (static_cast<std::size_t>(s.object) != o) continue;
      ++t.positives;
      t.covered += std::any_of(X.begin(), X.end(), [&](const Pose& x) {
        return (tcp(x) - tcp(s.X_OG)).norm() <= a.coverage_m;
      });
    }
    print_row(data.objects[o].name, t);
    for (Tally* sum : {&by_category[data.objects[o].category], &all}) {
      sum->samples += t.samples;
      sum->positives += t.positives;
      sum->covered += t.covered;
      for (std::size_t k = 0; k < t.outcomes.size(); ++k) sum->outcomes[k] += t.outcomes[k];
    }
  }
  std::printf("\n%-14s\n", "category");
  for (const auto& [category, t] : by_category) print_row(category, t);
  print_row("all", all);
  std::printf(
      "unseen objects: %zu samples, %.1f%% held in the shake test; coverage of %zu held "
      "grasps within %.3f m: %.1f%%\n",
      all.samples,
      100.0 * static_cast<double>(all.outcomes[static_cast<std::size_t>(sim::Outcome::kHeld)]) /
          static_cast<double>(std::max<std::size_t>(all.samples, 1)),
      all.positives, a.coverage_m,
      100.0 * static_cast<double>(all.covered) /
          static_cast<double>(std::max<std::size_t>(all.positives, 1)));
}

// Stability logits (and pose gradients) for N grasps of one object, per thread count, against
// LibTorch's own matrix-product rate in the same process.
void run_model_perf(const ModelPerfArgs& a) {
  const objects::ObjectModel object = load_one_object(a.objects, a.object);
  const learn::StabilityModel m = learn::StabilityModel::load(a.model);
  learn::CloudConfig clouds;
  clouds.observation.points = m.num_points();
  const std::vector<Vec3> cloud = learn::observe_cloud(object, clouds, 0);
  // Grasps facing the object from random directions, their pads near its surface.
  Rng rng(0, {0});
  const Vec3 centre = object.bounds().center();
  std::vector<Pose> X(static_cast<std::size_t>(a.grasps));
  for (Pose& x : X) {
    x.linear() = rng.rotation().toRotationMatrix();
    x.translation() = centre - x.linear() * Vec3(0, 0, grasp_frame::kTcpZ) + 0.02 * rng.normal3();
  }
  std::vector<double> logit(X.size());
  std::vector<refine::Tangent> grad(X.size());
  auto median = [&](auto&& f) {
    std::vector<double> t;
    for (int r = 0; r < a.repeats; ++r) {
      const auto start = std::chrono::steady_clock::now();
      f();
      t.push_back(seconds_since(start));
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  std::printf("stability model %s on %s: %zu grasps, %d cloud points (median of %d)\n",
              a.model.c_str(), object.name.c_str(), X.size(), m.num_points(), a.repeats);
  std::printf("%7s %6s %12s %12s %10s %14s %12s\n", "threads", "chunk", "logits (s)", "+grad (s)",
              "grad/val", "matmul GFLOP/s", "grasps/s");
  for (int threads = 1; threads <= a.threads_max; ++threads) {
    learn::set_torch_threads(threads);
    for (std::size_t chunk : a.chunks) {
      m.evaluate(cloud, X, logit, grad, chunk);  // warm-up
      const double tv = median([&] { m.evaluate(cloud, X, logit, {}, chunk); });
      const double tg = median([&] { m.evaluate(cloud, X, logit, grad, chunk); });
      std::printf("%7d %6zu %12.4f %12.4f %10.2f %14.1f %12.0f\n", threads, chunk, tv, tg, tg / tv,
                  learn::matmul_gflops(), static_cast<double>(X.size()) / tg);
    }
  }
}

}  // namespace graspflow::cli
