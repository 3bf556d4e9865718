// graspflow's side of learn_commands.h: this executable does not link LibTorch, so each body
// that runs a learned model hands the process over to graspflow-learn, which is built from the
// same command sources with LibTorch and installed beside it.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "graspflow/core/error.h"
#include "learn_commands.h"

namespace graspflow::cli {
namespace {

char** command_line = nullptr;

// Replaces this process by graspflow-learn (found beside /proc/self/exe, so a copied or
// installed pair works from anywhere) with the same argv and environment: same pid, open files,
// exit status and signals. graspflow-learn parses the command line again and runs it.
[[noreturn]] void hand_over(const std::string& command) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec)
    fail("/proc/self/exe", "{}: cannot find {} beside this executable, which runs '{}' (LibTorch)",
         ec.message(), GRASPFLOW_LEARN_EXECUTABLE, command);
  const fs::path learn = self.parent_path() / GRASPFLOW_LEARN_EXECUTABLE;
  // Started by a hand-over, this process should have been graspflow-learn: handing over again
  // would loop.
  if (const char* from = std::getenv(kHandoverVariable))
    fail(self.string(),
         "started as the LibTorch build by {}, but it is graspflow without LibTorch: rebuild or "
         "reinstall {}",
         from, learn.string());
  if (command_line == nullptr) fail(command, "no command line to hand over (start_process)");
  ::setenv(kHandoverVariable, self.c_str(), 1);
  std::fflush(nullptr);
  ::execv(learn.c_str(), command_line);
  const int error = errno;
  ::unsetenv(kHandoverVariable);
  fail(learn.string(),
       "{}: '{}' needs LibTorch, which runs in this executable (build or install it beside {})",
       std::strerror(error), command, self.filename().string());
}

}  // namespace

void start_process(int /*argc*/, char** argv) { command_line = argv; }

void ensure_libtorch(const std::string& command) { hand_over(command); }

void run_train(const std::string& model, const TrainArgs&) { hand_over("train " + model); }
void run_evaluate(const std::string& model, const EvaluateArgs&) { hand_over("evaluate " + model); }
void run_model_perf(const ModelPerfArgs&) { hand_over("perf stability"); }
void run_bench(const BenchArgs&) { hand_over("bench"); }
void run_vae_sample(const SampleOptions&) { hand_over("sample --sampler vae"); }
LearnedStability load_stability_classifier(const std::string&, const std::string&,
                                           const objects::ObjectModel*) {
  hand_over("refine --classifiers stability");
}

}  // namespace graspflow::cli
