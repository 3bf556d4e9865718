// The learned models: metrics, pose gradients, TorchScript round trips, invariance, determinism,
// overfitting a tiny set, a smoke training recipe end to end, and bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <tuple>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/learn/metrics.h"
#include "graspflow/learn/models.h"
#include "graspflow/learn/train.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/refine/refine.h"
#include "test_support.h"

namespace graspflow::learn {
namespace {

using testing::TempDir;

TEST(LearnConfig, ShippedConfigEqualsTheDefaults) {
  const auto loaded =
      load_config<TrainConfig>(std::filesystem::path(GRASPFLOW_SOURCE_DIR) / "configs/train.yaml");
  EXPECT_EQ(config_to_yaml(loaded), config_to_yaml(TrainConfig{}));
}

TEST(LearnMetrics, AucIsThePairwiseWinRate) {
  Rng rng(3, {0});
  std::vector<double> scores;
  std::vector<std::int8_t> labels;
  for (int i = 0; i < 300; ++i) {
    labels.push_back(rng.uniform() < 0.3);
    // Rounded scores make many ties.
    scores.push_back(std::round(4 * (rng.normal() + labels.back())) / 4);
  }
  double wins = 0, pairs = 0;
  for (std::size_t i = 0; i < scores.size(); ++i)
    for (std::size_t j = 0; j < scores.size(); ++j)
      if (labels[i] && !labels[j]) {
        pairs += 1;
        wins += scores[i] > scores[j] ? 1.0 : scores[i] == scores[j] ? 0.5 : 0.0;
      }
  EXPECT_NEAR(roc_auc(scores, labels), wins / pairs, 1e-12);
  EXPECT_TRUE(std::isnan(roc_auc(std::vector<double>{1, 2}, std::vector<std::int8_t>{1, 1})));
}

TEST(LearnMetrics, AveragePrecisionByHand) {
  // Ranked: + - + - : precision at the positives 1/1 and 2/3, recall steps 1/2 each.
  const std::vector<double> scores{0.9, 0.8, 0.7, 0.1};
  const std::vector<std::int8_t> labels{1, 0, 1, 0};
  EXPECT_NEAR(average_precision(scores, labels), 0.5 * 1.0 + 0.5 * 2.0 / 3.0, 1e-12);
  // One tied group of everything: precision = base rate.
  EXPECT_NEAR(average_precision(std::vector<double>(4, 0.0), labels), 0.5, 1e-12);
}

TEST(LearnMetrics, CalibrationBinsAndErrorByHand) {
  // Bin [0, 0.5): 0.1, 0.3 (one positive); bin [0.5, 1]: 0.6, 1.0 (both positive).
  const std::vector<double> p{0.1, 0.3, 0.6, 1.0};
  const std::vector<std::int8_t> labels{0, 1, 1, 1};
  const auto bins = reliability_bins(p, labels, 2);
  ASSERT_EQ(bins.size(), 2u);
  EXPECT_EQ(bins[0].count, 2u);
  EXPECT_NEAR(bins[0].mean_probability, 0.2, 1e-12);
  EXPECT_NEAR(bins[0].positive_rate, 0.5, 1e-12);
  EXPECT_EQ(bins[1].count, 2u);  // 1.0 falls in the last, closed bin
  EXPECT_NEAR(bins[1].mean_probability, 0.8, 1e-12);
  EXPECT_NEAR(expected_calibration_error(bins), 0.5 * 0.3 + 0.5 * 0.2, 1e-12);
  EXPECT_THROW_MESSAGE(reliability_bins(std::vector<double>{1.5}, std::vector<std::int8_t>{1}),
                       "probability 0", "1.5", "not in [0, 1]");
}

TEST(LearnMetrics, CalibratedPredictionsHaveSmallErrorAndShiftedOnesTheShift) {
  Rng rng(5, {0});
  std::vector<double> p, shifted;
  std::vector<std::int8_t> labels;
  for (int i = 0; i < 200000; ++i) {
    p.push_back(rng.uniform(0.0, 0.8));
    labels.push_back(rng.uniform() < p.back());
    shifted.push_back(p.back() + 0.2);
  }
  EXPECT_LT(expected_calibration_error(reliability_bins(p, labels)), 0.01);
  EXPECT_NEAR(expected_calibration_error(reliability_bins(shifted, labels)), 0.2, 0.01);
}

TEST(LearnMining, FarGraspsAreBeyondOrInsideTheObjectAndNeverHeld) {
  // A held-looking grasp: from above, TCP at the centre of a 5 x 4 x 8 cm box, closing across
  // its 5 cm side; the palm face is 5 mm above the top.
  const objects::ObjectModel box = objects::make_box_object("box", Vec3(0.05, 0.04, 0.08));
  Sample source;
  source.X_OG.linear() = Mat3(Eigen::AngleAxisd(M_PI, Vec3::UnitY()));  // z_G = -z_O
  source.X_OG.translation() = Vec3(0, 0, grasp_frame::kTcpZ);
  FarMiningConfig config;
  config.large_per_positive = 5;
  config.beyond_per_positive = 40;
  config.inside_per_positive = 40;
  Rng rng(3, {1});
  const std::vector<Sample> far = far_samples(source, box, config, rng);
  ASSERT_EQ(far.size(), 85u);
  const double radius = 0.5 * box.bounds().diagonal().norm();
  std::vector<Pose> beyond, inside;
  for (std::size_t i = 5; i < 45; ++i) {
    const double tcp_distance =
        (far[i].X_OG * Vec3(0, 0, grasp_frame::kTcpZ) - box.bounds().center()).norm();
    EXPECT_GE(tcp_distance, radius + config.beyond_min_m - 1e-12);
    EXPECT_LE(tcp_distance, radius + config.beyond_max_m + 1e-12);
    EXPECT_TRUE(far[i].X_OG.linear().isApprox(source.X_OG.linear()));
    beyond.push_back(far[i].X_OG);
  }
  for (std::size_t i = 45; i < 85; ++i) {
    const Vec3 step = far[i].X_OG.translation() - source.X_OG.translation();
    const double along = step.dot(source.X_OG.linear().col(2));
    EXPECT_NEAR(step.norm(), along, 1e-12) << "pushed along the approach axis only";
    EXPECT_GE(along, config.inside_min_m);
    EXPECT_LE(along, config.inside_max_m);
    inside.push_back(far[i].X_OG);
  }
  // Our own checks agree: nothing beyond is held, everything pushed 2 cm or more is in
  // collision (the palm passes the top face after 5 mm).
  sim::LabelConfig label;
  sim::Labeler labeler({box}, label);
  for (const sim::GraspRecord& r : labeler.label_poses(0, beyond))
    EXPECT_NE(r.result.outcome, sim::Outcome::kHeld);
  for (const sim::GraspRecord& r : labeler.label_poses(0, inside))
    EXPECT_EQ(r.result.outcome, sim::Outcome::kCollision);
  // The source itself holds (else the test says nothing about the far grasps' labels).
  EXPECT_EQ(labeler.label_poses(0, {source.X_OG})[0].result.outcome, sim::Outcome::kHeld);

  config.inside_min_m = 0.2;
  EXPECT_THROW_MESSAGE(far_samples(source, box, config, rng), "inside_min_m");
}

// A box, its observed clouds and random grasps near it labelled by a rule or at random.
struct TinySet {
  TrainingData data;
  TrainConfig config;
};

TinySet tiny_set(std::size_t grasps, bool random_labels, std::uint64_t seed) {
  TinySet s;
  s.config.seed = seed;
  s.config.clouds.clouds = 1;
  s.config.clouds.observation.points = 256;
  s.config.clouds.observation.width = 160;
  s.config.clouds.observation.height = 120;
  StabilityTrainConfig& st = s.config.stability;
  st.neighbours = 32;
  st.point_layers = {16, 32};
  st.head_layers = {32};
  st.augment_rotation = false;
  st.augment_translation_m = 0;
  st.batch = 64;
  VaeTrainConfig& vae = s.config.vae;
  vae.cloud_layers = {16, 32};
  vae.mlp_layers = {64};
  vae.batch = 64;
  s.data.objects.push_back(objects::make_box_object("box", Vec3(0.05, 0.04, 0.08)));
  s.data.clouds.push_back({observe_cloud(s.data.objects[0], s.config.clouds, 0)});
  Rng rng(seed, {7});
  for (std::size_t i = 0; i < grasps; ++i) {
    Sample sample;
    sample.X_OG.linear() = rng.rotation().toRotationMatrix();
    sample.X_OG.translation() =
        Vec3(0, 0, 0.04) - sample.X_OG.linear() * Vec3(0, 0, 0.1) + 0.02 * rng.normal3();
    const Vec3 tcp = sample.X_OG * Vec3(0, 0, grasp_frame::kTcpZ);
    sample.label = random_labels ? rng.uniform() < 0.5 : (tcp - Vec3(0, 0, 0.04)).norm() < 0.02;
    sample.has_aux = sample.label;
    s.data.train.add(sample);
  }
  s.data.validation = s.data.train.read_all();
  return s;
}

std::vector<double> logits_of(const StabilityModel& m, const TinySet& s,
                              std::vector<refine::Tangent>* grads = nullptr) {
  std::vector<Pose> X;
  for (const Sample& x : s.data.validation) X.push_back(x.X_OG);
  std::vector<double> d(X.size());
  if (grads) grads->resize(X.size());
  m.evaluate(s.data.clouds[0][0], X, d, grads ? std::span(*grads) : std::span<refine::Tangent>());
  return d;
}

TEST(LearnStability, TinyModelOverfitsATinySet) {
  TempDir dir;
  TinySet s = tiny_set(48, /*random_labels=*/true, 1);
  s.config.stability.epochs = 600;
  s.config.stability.learning_rate = 5e-3;
  TrainOptions options;
  options.out = dir / "m.pt";
  options.progress = false;
  const auto log = train_stability(s.data, s.config, "test", options);
  EXPECT_GT(log.back().validation_auc, 0.99) << "random labels memorised";
  EXPECT_LT(log.back().train_bce, 0.5 * log.front().train_bce);
  // The saved model is the best epoch and gives the logged AUC.
  const StabilityModel m = StabilityModel::load(options.out);
  std::vector<std::int8_t> labels;
  for (const Sample& x : s.data.validation) labels.push_back(x.label);
  double best = 0;
  for (const auto& e : log) best = std::max(best, e.validation_auc);
  EXPECT_NEAR(roc_auc(logits_of(m, s), labels), best, 1e-6);
  EXPECT_TRUE(std::filesystem::exists(dir / "m.pt.log.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "m.pt.checkpoint.pt"));
}

// A layer width of 0 is refused as the config file is read, naming file, line and field, and as
// a config set in code trains, naming the field; no model is written.
TEST(LearnStability, ALayerWidthOfZeroNamesTheField) {
  TrainConfig loaded;
  EXPECT_THROW_MESSAGE(load_config_text("stability:\n  point_layers: [64, 0]\n", "my.yaml", loaded),
                       "my.yaml:2: stability.point_layers: must be > 0, got 0");
  EXPECT_THROW_MESSAGE(load_config_text("vae:\n  mlp_layers: [-3]\n", "my.yaml", loaded),
                       "my.yaml:2: vae.mlp_layers: must be > 0, got -3");
  TempDir dir;
  TinySet s = tiny_set(8, false, 1);
  s.config.stability.head_layers = {32, 0};
  TrainOptions options;
  options.out = dir / "m.pt";
  options.progress = false;
  EXPECT_THROW_MESSAGE(train_stability(s.data, s.config, "test", options), "stability.head_layers",
                       "got 0");
  EXPECT_FALSE(std::filesystem::exists(options.out));
}

class TrainedTiny : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    set_ = new TinySet(tiny_set(120, false, 2));
    set_->config.stability.epochs = 20;
    TrainOptions options;
    options.out = *dir_ / "m.pt";
    options.progress = false;
    train_stability(set_->data, set_->config, "provenance: test", options);
  }
  static void TearDownTestSuite() {
    delete set_;
    delete dir_;
  }
  static TempDir* dir_;
  static TinySet* set_;
};
TempDir* TrainedTiny::dir_ = nullptr;
TinySet* TrainedTiny::set_ = nullptr;

TEST_F(TrainedTiny, PoseGradientMatchesFiniteDifferences) {
  const StabilityModel m = StabilityModel::load(*dir_ / "m.pt", /*double_precision=*/true);
  std::vector<refine::Tangent> grads;
  const std::vector<double> d = logits_of(m, *set_, &grads);
  const double h = 1e-6;
  int checked = 0;
  for (std::size_t i = 0; i < 20; ++i) {
    const Pose X = set_->data.validation[i].X_OG;
    for (int k = 0; k < 6; ++k) {
      refine::Tangent e = refine::Tangent::Zero();
      e[k] = h;
      const std::vector<Pose> Xp{refine::retract(X, e), refine::retract(X, -e)};
      std::vector<double> dp(2);
      m.evaluate(set_->data.clouds[0][0], Xp, dp, {});
      const double fd = (dp[0] - dp[1]) / (2 * h);
      EXPECT_NEAR(grads[i][k], fd, 1e-5 * (1 + std::abs(fd))) << "grasp " << i << " axis " << k;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 120);
  // Not a constant model: the gradients carry signal.
  double norm = 0;
  for (const auto& g : grads) norm += g.norm();
  EXPECT_GT(norm / static_cast<double>(grads.size()), 0.1);
}

TEST_F(TrainedTiny, TorchScriptRoundTripGivesIdenticalOutputs) {
  const StabilityModel m = StabilityModel::load(*dir_ / "m.pt");
  m.save(*dir_ / "copy.pt");
  const StabilityModel copy = StabilityModel::load(*dir_ / "copy.pt");
  EXPECT_EQ(logits_of(m, *set_), logits_of(copy, *set_));
  EXPECT_EQ(copy.provenance(), "provenance: test");
  EXPECT_EQ(copy.num_points(), 256);
}

TEST_F(TrainedTiny, MovingCloudAndGraspsTogetherKeepsTheLogits) {
  const StabilityModel m = StabilityModel::load(*dir_ / "m.pt");
  const std::vector<double> d = logits_of(m, *set_);
  Rng rng(5, {0});
  Pose M = Pose::Identity();
  M.linear() = rng.rotation().toRotationMatrix();
  M.translation() = Vec3(0.3, -0.2, 0.5);
  std::vector<Vec3> cloud;
  for (const Vec3& p : set_->data.clouds[0][0]) cloud.push_back(M * p);
  std::vector<Pose> X;
  for (const Sample& s : set_->data.validation) X.push_back(M * s.X_OG);
  std::vector<double> moved(X.size());
  m.evaluate(cloud, X, moved, {});
  for (std::size_t i = 0; i < d.size(); ++i)
    EXPECT_NEAR(moved[i], d[i], 1e-3 * (1 + std::abs(d[i])));
}

TEST_F(TrainedTiny, TrainingIsDeterministicBySeed) {
  TempDir dir;
  TrainOptions options;
  options.progress = false;
  const TinySet& s = *set_;
  TrainConfig config = s.config;
  options.out = dir / "again.pt";
  train_stability(s.data, config, "provenance: test", options);
  EXPECT_EQ(logits_of(StabilityModel::load(dir / "again.pt"), s),
            logits_of(StabilityModel::load(*dir_ / "m.pt"), s));
  config.seed += 1;
  options.out = dir / "other.pt";
  train_stability(s.data, config, "provenance: test", options);
  EXPECT_NE(logits_of(StabilityModel::load(dir / "other.pt"), s),
            logits_of(StabilityModel::load(*dir_ / "m.pt"), s));
}

TEST_F(TrainedTiny, IsARefineClassifier) {
  auto model = std::make_shared<const StabilityModel>(StabilityModel::load(*dir_ / "m.pt"));
  const std::vector<refine::ClassifierPtr> classifiers{
      std::make_shared<StabilityClassifier>(model)};
  std::vector<Pose> X;
  for (const Sample& s : set_->data.validation) X.push_back(s.X_OG);
  refine::Scene scene;
  scene.cloud_O = &set_->data.clouds[0][0];
  refine::RefineOptions options;
  options.method = refine::Method::kGradient;
  options.iterations = 10;
  const refine::RefineResult r = refine::refine(X, classifiers, scene, options);
  double before = 0, after = 0;
  for (std::size_t i = 0; i < r.n; ++i) {
    before += r.score(i, 0);
    after += r.final_score(i);
  }
  EXPECT_GT(after, before) << "gradient ascent on the model's logit raises its score";
}

TEST_F(TrainedTiny, BadModelsAndCloudsAreRefused) {
  const StabilityModel m = StabilityModel::load(*dir_ / "m.pt");
  std::vector<double> d(1);
  const std::vector<Pose> X{Pose::Identity()};
  std::vector<Vec3> cloud = set_->data.clouds[0][0];
  cloud.pop_back();
  const std::string model = (*dir_ / "m.pt").string();
  EXPECT_THROW_MESSAGE(m.evaluate(cloud, X, d, {}), model,
                       fmt::format("cloud has {} points", cloud.size()),
                       fmt::format("model takes {}", cloud.size() + 1));
  cloud.push_back(Vec3(std::nan(""), 0, 0));
  EXPECT_THROW_MESSAGE(m.evaluate(cloud, X, d, {}), model,
                       fmt::format("cloud point {} is not finite", cloud.size() - 1));
  { std::ofstream(*dir_ / "corrupt.pt") << "not a zip archive"; }
  EXPECT_THROW_MESSAGE(StabilityModel::load(*dir_ / "corrupt.pt"), (*dir_ / "corrupt.pt").string(),
                       "not a readable TorchScript model");
  EXPECT_THROW_MESSAGE(StabilityModel::load(*dir_ / "missing.pt"), (*dir_ / "missing.pt").string(),
                       "no such model file");
  // A stability model is not a VAE.
  EXPECT_THROW_MESSAGE(VaeModel::load(*dir_ / "m.pt"), model, "model kind is 'graspflow.stability'",
                       "expected 'graspflow.vae'");
}

class LearnVae : public ::testing::TestWithParam<std::string> {};

// Both conditionings (train.h): on the cloud's mean, and on an anchor point.
TEST_P(LearnVae, LearnsAndSamplesDeterministically) {
  TempDir dir;
  // Top-down grasps on the box's top face, a one-parameter family (the turn about the vertical).
  TinySet s = tiny_set(0, false, 3);
  Rng rng(4, {0});
  const Vec3 top_tcp(0, 0, 0.07);
  for (int i = 0; i < 128; ++i) {
    Sample x;
    x.label = 1;
    x.X_OG.linear() =
        Mat3(Eigen::AngleAxisd(rng.uniform(0, M_PI), Vec3::UnitZ())) *
        Mat3(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));  // approach (z of G) points down
    x.X_OG.translation() = top_tcp - x.X_OG.linear() * Vec3(0, 0, grasp_frame::kTcpZ);
    s.data.train.add(x);
  }
  s.data.validation = s.data.train.read_all();
  s.config.vae.epochs = 150;
  s.config.vae.conditioning = GetParam();
  TrainOptions options;
  options.out = dir / "vae.pt";
  options.progress = false;
  const auto log = train_vae(s.data, s.config, "test", options);
  EXPECT_LT(log.back().train_reconstruction_m, 0.03) << "control-point L1 (m)";
  const VaeModel vae = VaeModel::load(options.out);
  // An anchored model's extra latent picks the anchor.
  EXPECT_EQ(vae.latent_size(), GetParam() == "anchor" ? 3 : 2);
  const auto a = vae.sample(s.data.clouds[0][0], 50, 9), b = vae.sample(s.data.clouds[0][0], 50, 9);
  ASSERT_EQ(a.size(), 50u);
  double mean_tcp_distance = 0, widest_turn = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].isApprox(b[i]));
    EXPECT_LT(orthonormality_error(a[i].linear()), 1e-9);
    EXPECT_LT(a[i].linear().col(2).z(), -0.95) << "approach points down, as in the training set";
    widest_turn = std::max(
        widest_turn,
        std::acos(std::clamp(std::abs(a[i].linear().col(0).dot(a[0].linear().col(0))), 0.0, 1.0)));
    mean_tcp_distance += (a[i] * Vec3(0, 0, grasp_frame::kTcpZ) - top_tcp).norm();
  }
  EXPECT_LT(mean_tcp_distance / 50, 0.01) << "samples put the pads where the training grasps do";
  EXPECT_GT(widest_turn, 0.5) << "the latent spreads the samples over the turn about the vertical";
  // A VAE is not a stability model.
  EXPECT_THROW_MESSAGE(StabilityModel::load(options.out), options.out.string(),
                       "model kind is 'graspflow.vae'", "expected 'graspflow.stability'");
}

INSTANTIATE_TEST_SUITE_P(Conditioning, LearnVae, ::testing::Values("global", "anchor"));

TEST(LearnCalibrationPlot, BadInputIsNamedAndWritesNothing) {
  TempDir dir;
  std::ofstream(dir / "wrong.json") << R"({"schema": "graspflow.bench", "groups": []})";
  const std::string command = fmt::format(
      "/usr/bin/python3 {}/tools/calibration_plot.py {} {} > {} 2>&1", GRASPFLOW_SOURCE_DIR,
      (dir / "wrong.json").string(), (dir / "out.png").string(), (dir / "log").string());
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_CONTAINS(testing::read_bytes(dir / "log"), "wrong.json: not a graspflow calibration file");
  EXPECT_FALSE(std::filesystem::exists(dir / "out.png"));
}

// ---- the command line: a smoke recipe end to end, and bad input ----

class LearnCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    {
      std::ofstream(*dir_ / "objects.yaml")
          << "seed: 0\ninstances_per_category: 3\nunseen_per_category: 1\ndensity_kg_m3: 150\n"
             "friction: 1\ncategories: [box, cylinder, bottle]\n";
      std::ofstream(*dir_ / "train.yaml") << "clouds:\n  clouds: 1\nstability:\n  epochs: 6\n"
                                             "vae:\n  epochs: 4\n";
    }
    std::string err;
    ASSERT_EQ(testing::run_graspflow(
                  fmt::format("objects --config {} --out {}", (*dir_ / "objects.yaml").string(),
                              (*dir_ / "objs").string()),
                  &err),
              0)
        << err;
    ASSERT_EQ(testing::run_graspflow(
                  fmt::format("label --objects {} --grasps-per-object 150 --shards {} -q",
                              (*dir_ / "objs").string(), (*dir_ / "shards").string()),
                  &err),
              0)
        << err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  static TempDir* dir_;
};
TempDir* LearnCli::dir_ = nullptr;

TEST_F(LearnCli, SmokeRecipeBeatsChanceOnUnseenObjects) {
  std::string err, out;
  ASSERT_EQ(testing::run_graspflow(
                fmt::format("train stability --objects {} --shards {} --config "
                            "{} --out {} -q",
                            path("objs"), path("shards"), path("train.yaml"), path("stability.pt")),
                &err, &out),
            0)
      << err;
  ASSERT_EQ(testing::run_graspflow(fmt::format("evaluate stability --objects {} --shards {} "
                                               "--config {} --model {} -q --out {}",
                                               path("objs"), path("shards"), path("train.yaml"),
                                               path("stability.pt"), path("evaluation")),
                                   &err, &out),
            0)
      << err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(ROC-AUC ([0-9.]+))"))) << out;
  EXPECT_GT(std::stod(m[1]), 0.6) << out;
  // The calibration file: the three groups, bins that count every grasp, an ECE that is the
  // bins' weighted gap; far-away grasps are almost never held. The diagram is a PNG.
  const auto calibration =
      nlohmann::json::parse(testing::read_bytes(*dir_ / "evaluation/stability_calibration.json"));
  EXPECT_EQ(calibration["schema"], "graspflow.calibration");
  ASSERT_EQ(calibration["groups"].size(), 3u);
  for (const auto& group : calibration["groups"]) {
    std::size_t counted = 0;
    double gap = 0;
    for (const auto& bin : group["bins"]) {
      counted += bin["count"].get<std::size_t>();
      if (bin["count"].get<std::size_t>() > 0)
        gap += bin["count"].get<double>() *
               std::abs(bin["positive_rate"].get<double>() - bin["mean_probability"].get<double>());
    }
    EXPECT_EQ(counted, group["grasps"].get<std::size_t>()) << group["name"];
    ASSERT_GT(counted, 0u) << group["name"];
    EXPECT_NEAR(group["expected_calibration_error"].get<double>(), gap / counted, 1e-9);
  }
  EXPECT_EQ(calibration["groups"][2]["name"], "far");
  EXPECT_LT(calibration["groups"][2]["held"].get<double>(),
            0.05 * calibration["groups"][2]["grasps"].get<double>());
  EXPECT_EQ(testing::read_bytes(*dir_ / "evaluation/stability_reliability.png").substr(1, 3),
            "PNG");
  ASSERT_EQ(testing::run_graspflow(
                fmt::format("train vae --objects {} --shards {} --config {} "
                            "--out {} -q",
                            path("objs"), path("shards"), path("train.yaml"), path("vae.pt")),
                &err, &out),
            0)
      << err;
  // A VAE has no ROC-AUC: its summary and log give its own loss terms, nothing undefined.
  EXPECT_CONTAINS(out, "reconstruction");
  EXPECT_NOT_CONTAINS(out, "nan");
  const std::string vae_log = testing::read_bytes(*dir_ / "vae.pt.log.csv");
  EXPECT_EQ(
      vae_log.substr(0, vae_log.find('\n')),
      "epoch,train_loss,train_reconstruction_m,train_kl,train_anchor_ce,validation_loss,seconds");
  EXPECT_NOT_CONTAINS(vae_log, "nan");
  ASSERT_EQ(testing::run_graspflow(
                fmt::format("evaluate vae --objects {} --shards {} --config {} "
                            "--model {} -n 40 -q",
                            path("objs"), path("shards"), path("train.yaml"), path("vae.pt")),
                &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "held in the shake test");

  // The trained models from the other commands: VAE samples, refined under the classifier.
  ASSERT_EQ(testing::run_graspflow(fmt::format("sample --sampler vae --model {} --objects {} "
                                               "--object box_002 -n 30 --seed 4 --out {}",
                                               path("vae.pt"), path("objs"), path("vae_grasps.h5")),
                                   &err, &out),
            0)
      << err;
  ASSERT_EQ(testing::run_graspflow(fmt::format("refine --grasps {} --objects {} --object box_002 "
                                               "--classifiers stability --stability-model {} "
                                               "--method gradient --iterations 5 --out {}",
                                               path("vae_grasps.h5"), path("objs"),
                                               path("stability.pt"), path("refined.h5")),
                                   &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "refine: 30 grasps");
  EXPECT_EQ(
      testing::run_graspflow(fmt::format("refine --grasps {} --objects {} --object box_002 "
                                         "--classifiers stability --out {}",
                                         path("vae_grasps.h5"), path("objs"), path("refined2.h5")),
                             &err),
      1);
  EXPECT_CONTAINS(err, "--stability-model");
}

// A training set past the store's memory limit is streamed from disk: the same samples, the
// same mined grasps, the same validation set as in memory.
TEST_F(LearnCli, TrainingDataSpilledToDiskIsTheInMemoryData) {
  const std::vector<objects::ObjectModel> objects = objects::read_object_set(path("objs"));
  TrainConfig config;
  config.clouds.clouds = 1;
  LoadOptions options;
  options.progress = false;
  options.mine_with = sim::LabelConfig{};
  const TrainingData in_memory = load_training_data(path("shards"), objects, config, options);
  options.memory_limit = 100;
  const TrainingData on_disk = load_training_data(path("shards"), objects, config, options);
  ASSERT_FALSE(in_memory.train.on_disk());
  ASSERT_TRUE(on_disk.train.on_disk());
  EXPECT_GT(in_memory.mined, 100u);
  EXPECT_EQ(on_disk.mined, in_memory.mined);
  EXPECT_EQ(on_disk.train.size(), in_memory.train.size());
  EXPECT_EQ(on_disk.train.positives(), in_memory.train.positives());
  auto key = [](const Sample& a) {
    return std::tuple(a.object, a.X_OG.translation().x(), a.X_OG.translation().y(),
                      a.X_OG.translation().z(), a.X_OG.linear()(0, 0), a.label);
  };
  auto sorted = [&](std::vector<Sample> v) {
    std::sort(v.begin(), v.end(),
              [&](const Sample& a, const Sample& b) { return key(a) < key(b); });
    return v;
  };
  const std::vector<Sample> a = sorted(in_memory.train.read_all()),
                            b = sorted(on_disk.train.read_all());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].X_OG.matrix(), b[i].X_OG.matrix()) << i;
    EXPECT_EQ(a[i].label, b[i].label) << i;
    EXPECT_EQ(a[i].has_aux, b[i].has_aux) << i;
    EXPECT_EQ(a[i].aux_target, b[i].aux_target) << i;
  }
  ASSERT_EQ(on_disk.validation.size(), in_memory.validation.size());
  for (std::size_t i = 0; i < on_disk.validation.size(); ++i)
    EXPECT_EQ(on_disk.validation[i].X_OG.matrix(), in_memory.validation[i].X_OG.matrix());
}

TEST_F(LearnCli, SingleClassAndWrongSchemaAreRefusedWithoutAModel) {
  std::string err;
  // Only the first shard's worth of one class: a set where nothing is held.
  const std::string empty = path("no_positives");
  std::filesystem::create_directories(empty);
  const std::string script = fmt::format(
      "import h5py, shutil\n"
      "shutil.copy('{0}/shard-00000.h5', '{1}/shard-00000.h5')\n"
      "f = h5py.File('{1}/shard-00000.h5', 'r+')\n"
      "f['outcome'][...] = 1\n"
      "f.close()\n",
      path("shards"), empty);
  ASSERT_EQ(std::system(fmt::format("/usr/bin/python3 -c \"{}\"", script).c_str()), 0);
  EXPECT_EQ(
      testing::run_graspflow(fmt::format("train stability --objects {} --shards {} --out {} -q",
                                         path("objs"), empty, path("bad.pt")),
                             &err),
      1);
  EXPECT_CONTAINS(err, "single class");
  EXPECT_FALSE(std::filesystem::exists(path("bad.pt")));

  const std::string other = path("other_schema");
  std::filesystem::create_directories(other);
  ASSERT_EQ(std::system(fmt::format("/usr/bin/python3 -c \"import h5py, shutil; shutil.copy('{0}/"
                                    "shard-00000.h5', '{1}/shard-00000.h5'); f = h5py.File('{1}/"
                                    "shard-00000.h5', 'r+'); f.attrs['schema_version'] = 99\"",
                                    path("shards"), other)
                            .c_str()),
            0);
  EXPECT_EQ(testing::run_graspflow(fmt::format("train vae --objects {} --shards {} --out {} -q",
                                               path("objs"), other, path("bad.pt")),
                                   &err),
            1);
  EXPECT_CONTAINS(err, "schema version 99");
  EXPECT_FALSE(std::filesystem::exists(path("bad.pt")));
}

TEST_F(LearnCli, AFolderAsTheModelIsRefusedBeforeAnyOutput) {
  // It used to train, fail on the last write, and leave the checkpoint and the log behind.
  const std::string folder = path("model_folder");
  std::filesystem::create_directories(folder);
  std::string err;
  EXPECT_EQ(
      testing::run_graspflow(fmt::format("train vae --objects {} --shards {} --config {} "
                                         "--out {} -q",
                                         path("objs"), path("shards"), path("train.yaml"), folder),
                             &err),
      1);
  EXPECT_CONTAINS(err, folder + ": is a folder");
  EXPECT_FALSE(std::filesystem::exists(folder + ".checkpoint.pt"));
  EXPECT_FALSE(std::filesystem::exists(folder + ".log.csv"));
  EXPECT_TRUE(std::filesystem::is_empty(folder));
}

}  // namespace
}  // namespace graspflow::learn
