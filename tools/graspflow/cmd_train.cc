// graspflow train stability|vae, evaluate stability|vae and perf stability: the options. The
// bodies run LibTorch models: learn_train.cc (learn_commands.h says where they run).
#include <memory>
#include <string>

#include "learn_commands.h"

namespace graspflow::cli {

void add_model_perf_commands(CLI::App& perf) {
  auto a = std::make_shared<ModelPerfArgs>();
  CLI::App* cmd = perf.add_subcommand(
      "stability", "Stability logits and pose gradients for N grasps, per thread count");
  add_object_source_options(*cmd, a->objects);
  cmd->add_option("--object", a->object, "Object name in the --objects set");
  cmd->add_option("--model", a->model, "Stability model (TorchScript)")->required();
  cmd->add_option("-n,--grasps", a->grasps, "Grasps")->check(PositiveInteger);
  cmd->add_option("--repeats", a->repeats, "Timed repeats")->check(PositiveInteger);
  cmd->add_option("--threads-max", a->threads_max, "Measure 1..N threads")->check(PositiveInteger);
  cmd->add_option("--chunks", a->chunks, "Grasps per model call to measure (default: the default)")
      ->check(PositiveInteger);
  cmd->callback([a] { run_guarded("perf stability", [&] { run_model_perf(*a); }); });
}

void add_train_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "train", "Train a learned model (stability classifier or grasp VAE) on labeled shards");
  cmd->require_subcommand(1);
  for (const std::string model : {"stability", "vae"}) {
    auto a = std::make_shared<TrainArgs>();
    CLI::App* sub = cmd->add_subcommand(
        model, model == "stability"
                   ? "The stability classifier (shake-test label from cloud and grasp)"
                   : "The grasp VAE (samples held grasps from the cloud)");
    add_object_source_options(*sub, a->objects);
    sub->add_option("--shards", a->shards, "Labeled dataset folder (graspflow label)")
        ->required()
        ->check(ExistingDirectory);
    sub->add_option("--out", a->out, "Output model (TorchScript .pt)")->required();
    sub->add_option("--config", a->config, "Training config YAML (default: configs/train.yaml)")
        ->check(ExistingFile);
    sub->add_option("--seed", a->seed, "Random seed (overrides the config's)");
    sub->add_option("--epochs", a->epochs, "Epochs (overrides the config's)")
        ->check(PositiveInteger);
    sub->add_option("--log", a->log, "Training log CSV (default: OUT.log.csv)");
    sub->add_option("--threads,-j", a->threads, "Threads")->check(PositiveInteger);
    sub->add_flag("--quiet,-q", a->quiet, "No progress display");
    sub->callback([model, a] { run_guarded("train " + model, [&] { run_train(model, *a); }); });
  }

  CLI::App* ev = app.add_subcommand(
      "evaluate", "Evaluate a learned model on the unseen objects of a labeled dataset");
  ev->require_subcommand(1);
  for (const std::string model : {"stability", "vae"}) {
    auto a = std::make_shared<EvaluateArgs>();
    CLI::App* sub = ev->add_subcommand(
        model, model == "stability"
                   ? "ROC-AUC, average precision and calibration of the shake-test "
                     "label, on the dataset's and on mined grasps"
                   : "Share of samples held in the shake test, and coverage");
    add_object_source_options(*sub, a->objects);
    sub->add_option("--shards", a->shards, "Labeled dataset folder")
        ->required()
        ->check(ExistingDirectory);
    sub->add_option("--model", a->model, "Model (TorchScript .pt)")->required();
    sub->add_option("--config", a->config, "Training config YAML (its cloud settings)")
        ->check(ExistingFile);
    sub->add_option("--threads,-j", a->threads, "Threads")->check(PositiveInteger);
    sub->add_flag("--quiet,-q", a->quiet, "No progress display");
    if (model == "stability") {
      sub->add_option("--out", a->out,
                      "Folder for stability_calibration.json and stability_reliability.png");
      sub->add_option("--bins", a->bins, "Calibration bins")->check(IntegerRange(1, 1000));
    }
    if (model == "vae") {
      sub->add_option("-n,--samples", a->samples, "Samples per object")->check(PositiveInteger);
      sub->add_option("--seed", a->seed, "Random seed of the latents");
      sub->add_option("--coverage-m", a->coverage_m, "Coverage radius (m)")->check(PositiveNumber);
    }
    sub->callback(
        [model, a] { run_guarded("evaluate " + model, [&] { run_evaluate(model, *a); }); });
  }
}

}  // namespace graspflow::cli
