// PyTorch both ways: graspflow's models load in Python PyTorch (torch.jit.load) and give
// graspflow's outputs to 1e-5; models written in PyTorch (tools/torch_models.py) run in
// `graspflow sample --sampler vae` and `graspflow refine --stability-model`, with PyTorch's own
// outputs; models graspflow must refuse are refused naming the file and the attribute.
// The Python side is tests/torch_roundtrip.py, run with Debian's /usr/bin/python3 (python3-torch).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>

#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/rng.h"
#include "graspflow/learn/models.h"
#include "graspflow/learn/train.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/refine/refine.h"
#include "test_support.h"

namespace graspflow::learn {
namespace {

using testing::TempDir;
namespace fs = std::filesystem;

const fs::path kSource = GRASPFLOW_SOURCE_DIR;

// Runs `/usr/bin/python3 ARGS`; returns its exit status with its stdout and stderr in `output`.
int run_python(const std::string& args, std::string* output) {
  TempDir log;
  const std::string cmd = fmt::format("/usr/bin/python3 {} >{} 2>&1", args, (log / "out").string());
  const int status = std::system(cmd.c_str());
  *output = testing::read_bytes(log / "out");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void write_array(const fs::path& dir, const std::string& name, const std::vector<double>& values,
                 const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  ASSERT_EQ(values.size(), n) << name;
  std::ofstream(dir / (name + ".bin"), std::ios::binary)
      .write(reinterpret_cast<const char*>(values.data()),
             static_cast<std::streamsize>(values.size() * sizeof(double)));
  std::ofstream shapes(dir / "shapes.txt", std::ios::app);
  shapes << name;
  for (std::size_t d : shape) shapes << ' ' << d;
  shapes << '\n';
}

std::vector<double> flatten(std::span<const Pose> X) {
  std::vector<double> v;
  for (const Pose& p : X)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) v.push_back(p.matrix()(r, c));
  return v;
}

// Evaluates dir/stability.pt and dir/vae.pt with graspflow on `cloud`, grasps X and latents z
// (seeded), writes inputs and outputs beside them and has PyTorch check them; returns graspflow's
// logits.
std::vector<double> check_in_pytorch(const fs::path& dir, const std::vector<Vec3>& cloud,
                                     const std::vector<Pose>& X, const std::string& provenance) {
  const StabilityModel stability = StabilityModel::load(dir / "stability.pt");
  const VaeModel vae = VaeModel::load(dir / "vae.pt");
  std::vector<double> logits(X.size());
  stability.evaluate(cloud, X, logits, {});
  const auto L = static_cast<std::size_t>(vae.latent_size());
  Rng rng(11, {0});
  std::vector<double> z(X.size() * L);
  for (double& v : z) v = rng.normal();
  const std::vector<Pose> decoded = vae.decode(cloud, z);
  EXPECT_EQ(decoded.size(), X.size());

  std::vector<double> points;
  for (const Vec3& p : cloud) points.insert(points.end(), {p.x(), p.y(), p.z()});
  fs::remove(dir / "shapes.txt");
  write_array(dir, "cloud", points, {cloud.size(), 3});
  write_array(dir, "grasps", flatten(X), {X.size(), 4, 4});
  write_array(dir, "logits", logits, {X.size()});
  write_array(dir, "z", z, {X.size(), L});
  write_array(dir, "poses", flatten(decoded), {X.size(), 4, 4});
  std::string output;
  EXPECT_EQ(
      run_python(fmt::format("{} check {} '{}'", (kSource / "tests/torch_roundtrip.py").string(),
                             dir.string(), provenance),
                 &output),
      0)
      << output;
  EXPECT_CONTAINS(output, "reproduces graspflow to 1e-05");
  std::printf("%s", output.c_str());  // the differences measured, for the log
  // The logits are not all alike (a constant would match trivially).
  EXPECT_GT(*std::max_element(logits.begin(), logits.end()) -
                *std::min_element(logits.begin(), logits.end()),
            1e-4);
  return logits;
}

// Random grasps about a box, their hands near its centre (as in learn_test.cc's tiny set), seeded.
std::vector<Pose> grasps_near_box(std::size_t n, std::uint64_t seed) {
  Rng rng(seed, {7});
  std::vector<Pose> X(n, Pose::Identity());
  for (Pose& p : X) {
    p.linear() = rng.rotation().toRotationMatrix();
    p.translation() = Vec3(0, 0, 0.04) - p.linear() * Vec3(0, 0, 0.1) + 0.02 * rng.normal3();
  }
  return X;
}

TEST(TorchInterop, GraspflowModelsReproduceInPyTorch) {
  TempDir dir;
  TrainConfig config;
  config.seed = 5;
  config.clouds.clouds = 1;
  config.clouds.observation.points = 256;
  config.clouds.observation.width = 160;
  config.clouds.observation.height = 120;
  config.stability.neighbours = 32;
  config.stability.point_layers = {16, 32};
  config.stability.head_layers = {32};
  config.stability.batch = 64;
  config.stability.epochs = 3;
  config.vae.cloud_layers = {16, 32};
  config.vae.mlp_layers = {64};
  config.vae.batch = 64;
  config.vae.epochs = 3;
  TrainingData data;
  data.objects.push_back(objects::make_box_object("box", Vec3(0.05, 0.04, 0.08)));
  data.clouds.push_back({observe_cloud(data.objects[0], config.clouds, 0)});
  const std::vector<Pose> X = grasps_near_box(64, 5);
  for (std::size_t i = 0; i < X.size(); ++i) {
    Sample s;
    s.X_OG = X[i];
    s.label = i % 2 == 0;
    s.has_aux = s.label;
    data.train.add(s);
  }
  data.validation = data.train.read_all();
  TrainOptions options;
  options.progress = false;
  options.out = dir / "stability.pt";
  train_stability(data, config, "provenance: torch_interop_test", options);
  options.out = dir / "vae.pt";
  train_vae(data, config, "provenance: torch_interop_test", options);
  check_in_pytorch(dir.path(), data.clouds[0][0], grasps_near_box(40, 6),
                   "provenance: torch_interop_test");
}

class PyTorchModels : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    std::string output;
    ASSERT_EQ(run_python(fmt::format("{} --stability {} --vae {} --num-points 1024 --latent 3 "
                                     "--seed 7",
                                     (kSource / "tools/torch_models.py").string(),
                                     path("stability.pt"), path("vae.pt")),
                         &output),
              0)
        << output;
    std::ofstream(*dir_ / "objects.yaml")
        << "seed: 0\ninstances_per_category: 1\nunseen_per_category: 0\ndensity_kg_m3: 150\n"
           "friction: 1\ncategories: [box]\n";
    std::string err;
    ASSERT_EQ(
        testing::run_graspflow(
            fmt::format("objects --config {} --out {}", path("objects.yaml"), path("objs")), &err),
        0)
        << err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  static TempDir* dir_;
};
TempDir* PyTorchModels::dir_ = nullptr;

std::vector<Pose> read_grasps(const std::string& file) {
  const h5::File f = h5::File::open_read(file);
  std::vector<hsize_t> shape;
  const std::vector<double> v = h5::read<double>(f.root(), "transforms", &shape);
  EXPECT_EQ(shape.size(), 3u);
  std::vector<Pose> X(v.size() / 16, Pose::Identity());
  for (std::size_t i = 0; i < X.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) X[i].matrix()(r, c) = v[i * 16 + r * 4 + c];
  return X;
}

TEST_F(PyTorchModels, RunInGraspflowSampleAndRefine) {
  std::string err, out;
  ASSERT_EQ(testing::run_graspflow(fmt::format("sample --sampler vae --model {} --objects {} "
                                               "--object box_000 -n 24 --seed 4 --out {}",
                                               path("vae.pt"), path("objs"), path("vae.h5")),
                                   &err, &out),
            0)
      << err;
  const std::vector<Pose> sampled = read_grasps(path("vae.h5"));
  ASSERT_EQ(sampled.size(), 24u);
  for (const Pose& p : sampled) {
    EXPECT_LT(orthonormality_error(p.linear()), 1e-9);
    EXPECT_GT(p.linear().determinant(), 0.0);
  }
  ASSERT_EQ(testing::run_graspflow(
                fmt::format("refine --grasps {} --objects {} --object box_000 "
                            "--classifiers stability --stability-model {} "
                            "--method gradient --iterations 5 --out {}",
                            path("vae.h5"), path("objs"), path("stability.pt"), path("refined.h5")),
                &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "refine: 24 grasps");
  const std::vector<Pose> refined = read_grasps(path("refined.h5"));
  ASSERT_EQ(refined.size(), 24u);
  double moved = 0;
  for (std::size_t i = 0; i < refined.size(); ++i) {
    EXPECT_LT(orthonormality_error(refined[i].linear()), 1e-9);
    moved = std::max(moved, (refined[i].translation() - sampled[i].translation()).norm());
  }
  EXPECT_GT(moved, 1e-6) << "the PyTorch model's pose gradient moved the grasps";

  // Exactness: graspflow's outputs for the PyTorch models are PyTorch's own, on the VAE's
  // grasps and a 1024-point cloud of the box.
  TrainConfig config;
  const objects::ObjectModel box = objects::load_object(path("objs") + "/box_000");
  const std::vector<Vec3> cloud = observe_cloud(box, config.clouds, 0);
  ASSERT_EQ(cloud.size(), 1024u);
  const std::vector<Pose> again = VaeModel::load(path("vae.pt")).sample(cloud, 24, 4);
  for (std::size_t i = 0; i < sampled.size(); ++i)
    EXPECT_TRUE(again[i].isApprox(sampled[i], 1e-12)) << "sample used this cloud, grasp " << i;
  const std::vector<double> logits =
      check_in_pytorch(dir_->path(), cloud, sampled, "written_by: tools/torch_models.py");
  // refine's logits of its input grasps are those logits (so PyTorch's, to 1e-5).
  const std::vector<double> initial =
      h5::read<double>(h5::File::open_read(path("refined.h5")).root(), "initial_logits");
  ASSERT_EQ(initial.size(), logits.size());
  for (std::size_t i = 0; i < logits.size(); ++i)
    EXPECT_NEAR(initial[i], logits[i], 1e-9) << "grasp " << i;
}

TEST_F(PyTorchModels, StabilityPoseGradientMatchesFiniteDifferences) {
  // refine's gradient of the PyTorch model (autograd through the TorchScript, float64).
  const StabilityModel m = StabilityModel::load(path("stability.pt"), /*double_precision=*/true);
  TrainConfig config;
  const std::vector<Vec3> cloud =
      observe_cloud(objects::load_object(path("objs") + "/box_000"), config.clouds, 0);
  const std::vector<Pose> X = grasps_near_box(8, 9);
  std::vector<double> d(X.size());
  std::vector<refine::Tangent> grads(X.size());
  m.evaluate(cloud, X, d, grads);
  const double h = 1e-6;
  double norm = 0;
  for (std::size_t i = 0; i < X.size(); ++i) {
    norm += grads[i].norm();
    for (int k = 0; k < 6; ++k) {
      refine::Tangent e = refine::Tangent::Zero();
      e[k] = h;
      const std::vector<Pose> Xp{refine::retract(X[i], e), refine::retract(X[i], -e)};
      std::vector<double> dp(2);
      m.evaluate(cloud, Xp, dp, {});
      const double fd = (dp[0] - dp[1]) / (2 * h);
      EXPECT_NEAR(grads[i][k], fd, 1e-5 * (1 + std::abs(fd))) << "grasp " << i << " axis " << k;
    }
  }
  EXPECT_GT(norm / static_cast<double>(X.size()), 1e-3) << "the gradient is not zero";
}

TEST_F(PyTorchModels, ModelsBreakingTheContractAreRefusedNamingFileAndAttribute) {
  std::string output;
  ASSERT_EQ(run_python(fmt::format("{} bad {}", (kSource / "tests/torch_roundtrip.py").string(),
                                   dir_->path().string()),
                       &output),
            0)
      << output;
  EXPECT_THROW_MESSAGE(StabilityModel::load(path("version2.pt")), path("version2.pt"),
                       "contract_version 2");
  EXPECT_THROW_MESSAGE(VaeModel::load(path("no_kind.pt")), path("no_kind.pt"), "'kind'");
  EXPECT_THROW_MESSAGE(VaeModel::load(path("stability.pt")),
                       "kind is 'graspflow.stability', expected 'graspflow.vae'");
  // And from the command line, before any output.
  std::string err;
  EXPECT_EQ(testing::run_graspflow(fmt::format("sample --sampler vae --model {} --objects {} "
                                               "--object box_000 -n 4 --out {}",
                                               path("no_kind.pt"), path("objs"), path("bad.h5")),
                                   &err),
            1);
  EXPECT_CONTAINS(err, path("no_kind.pt"));
  EXPECT_CONTAINS(err, "'kind'");
  EXPECT_FALSE(fs::exists(path("bad.h5")));
}

}  // namespace
}  // namespace graspflow::learn
