// The command bodies that run LibTorch models (learn/), and where they run.
//
// The command sources are built into two executables: `graspflow`, which does not link LibTorch
// (its loading and relocation take most of a second at every start, docs/performance.md), and
// `graspflow-learn` beside it, which does. Both define every command and option the same way
// (main.cc and cmd_*.cc); only the bodies declared here differ. In graspflow-learn they are
// learn_*.cc. In graspflow (handover.cc) each one replaces the process by graspflow-learn with
// the same command line (execv: same pid, environment, stdin/stdout/stderr, exit status and
// signals), which parses it again and runs the body. So graspflow parses every command line and
// prints every help itself, and a command pays for LibTorch only when it runs a model.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "graspflow/core/pose.h"
#include "graspflow/learn/models.h"
#include "graspflow/refine/classifier.h"

namespace graspflow::cli {

// Set in graspflow-learn's environment by a hand-over (to graspflow's path). graspflow finding it
// set was started as graspflow-learn: it fails instead of handing over again in a loop.
inline constexpr const char* kHandoverVariable = "GRASPFLOW_HANDED_OVER";
// main() calls this first: graspflow keeps the command line for a hand-over; graspflow-learn
// clears the hand-over mark from its environment (see ensure_libtorch).
void start_process(int argc, char** argv);
// For a command that finds out while running that it needs LibTorch (refine with 'stability'):
// returns at once in graspflow-learn; in graspflow hands the process over to graspflow-learn
// and does not return (or throws, naming the path, when graspflow-learn cannot run).
void ensure_libtorch(const std::string& command);

struct TrainArgs {
  ObjectSource objects;
  std::string shards, out, config, log;
  std::optional<std::uint64_t> seed;
  std::optional<int> epochs;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool quiet = false;
};
// graspflow train stability|vae
void run_train(const std::string& model, const TrainArgs& a);

struct EvaluateArgs {
  ObjectSource objects;
  std::string shards, model, config, out;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::int64_t samples = 200;
  std::uint64_t seed = 0;
  double coverage_m = 0.02;
  int bins = 10;
  bool quiet = false;
};
// graspflow evaluate stability|vae
void run_evaluate(const std::string& model, const EvaluateArgs& a);

struct ModelPerfArgs {
  ObjectSource objects;
  std::string object, model;
  std::int64_t grasps = 1000;
  int repeats = 5, threads_max = 2;
  std::vector<std::size_t> chunks{learn::kDefaultStabilityChunk};
};
// graspflow perf stability
void run_model_perf(const ModelPerfArgs& a);

struct BenchArgs {
  ObjectSource objects;
  std::string config, out, stability_model, vae_model;
  std::optional<std::uint64_t> seed;
  std::optional<int> grasps;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool force = false, quiet = false;
};
// graspflow bench (every benchmark runs the stability model, benchmark.h)
void run_bench(const BenchArgs& a);

struct SampleOptions {
  ObjectSource objects;
  std::string object_name, sampler = "antipodal", config_file, cloud_from = "mesh", out_file;
  std::string model;
  std::int64_t count = 0, seed = 0;
  int threads = 0;
  bool quiet = false;
};
// graspflow sample --sampler vae
void run_vae_sample(const SampleOptions& options);

// The learned stability classifier of refine --classifiers stability: the model, and the cloud
// it scores on (read from `cloud_file`, else rendered from `object` as in training, which must
// then be given).
struct LearnedStability {
  refine::ClassifierPtr classifier;
  std::vector<Vec3> cloud;
};
LearnedStability load_stability_classifier(const std::string& model_file,
                                           const std::string& cloud_file,
                                           const objects::ObjectModel* object);

}  // namespace graspflow::cli
