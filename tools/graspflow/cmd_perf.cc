// graspflow perf label: the labeler's speed against a bare mj_step loop on the same
// compiled model, in the same process, per category of the object set.
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/sim/grasp_checks.h"
#include "graspflow/sim/labeler.h"
#include "resource_usage.h"

namespace graspflow::cli {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct CategoryFigures {
  std::string object;
  int candidates = 0, shake_tests = 0;
  double candidate_s = 0, shake_s = 0;
  std::uint64_t steps = 0;
  double bare_steps_per_s = 0;
};

// Labels `n` candidates of one object on one thread, timing the shake tests apart, then steps
// the same compiled model bare (mj_step only) for as many steps, from a held grasp.
CategoryFigures measure_object(const objects::ObjectModel& object, const sim::LabelConfig& config,
                               int n) {
  CategoryFigures f;
  f.object = object.name;
  const sim::World world(object, config.world);
  const sim::GraspChecker checker(world);
  const sim::CandidateGenerator candidates(world.object(), config.candidates);
  const sim::ShakeTest test(config.shake);
  sim::WorldData data(world);
  Pose held_grasp = Pose::Identity();
  bool found_held = false;
  const auto start = Clock::now();
  for (int i = 0; i < n; ++i) {
    const sim::Candidate c = candidates.candidate(config.seed, 0, static_cast<std::uint64_t>(i));
    const auto shake_start = Clock::now();
    const sim::TrialResult r = sim::label_grasp(checker, test, data, c.X_OG);
    if (r.steps > 0) {
      f.shake_s += seconds_since(shake_start);
      ++f.shake_tests;
      f.steps += static_cast<std::uint64_t>(r.steps);
    }
    if (r.held() && !found_held) {
      held_grasp = c.X_OG;
      found_held = true;
    }
  }
  f.candidate_s = seconds_since(start);
  f.candidates = n;
  // The bound: mj_step alone, same model, same kind of state (closed on the object). The
  // grasp closes through WorldData (its drive moves the set points) before each bare run, and
  // those closing steps are not timed.
  const mjModel* m = world.model();
  mjData* d = data.data();
  auto close_on_object = [&] {
    data.reset(held_grasp, 0.04);
    data.command_close();
    for (int s = 0; s < 200 && !(data.pad_touches_object(0) && data.pad_touches_object(1)); ++s)
      data.step();
    data.step();  // the step that switches the drive to squeezing
  };
  const std::uint64_t bare_steps = std::max<std::uint64_t>(f.steps, 2000);
  double bare_s = 0;
  for (std::uint64_t done = 0; done < bare_steps;) {
    close_on_object();  // restart the grasp now and then, as trials do
    const std::uint64_t run = std::min<std::uint64_t>(500, bare_steps - done);
    const auto bare_start = Clock::now();
    for (std::uint64_t s = 0; s < run; ++s) mj_step(m, d);
    bare_s += seconds_since(bare_start);
    done += run;
  }
  f.bare_steps_per_s = static_cast<double>(bare_steps) / bare_s;
  return f;
}

void run_label_perf(const ObjectSource& source, int per_object, int threads_max) {
  const std::vector<objects::ObjectModel> objects = load_objects(source);
  sim::LabelConfig config;
  config.grasps_per_object = per_object;
  // One object per category: the first of each.
  std::map<std::string, const objects::ObjectModel*> first_of;
  for (const auto& o : objects) first_of.try_emplace(o.category, &o);
  std::printf("graspflow perf label: %d candidates per object, one thread\n", per_object);
  std::printf("%-12s %-14s %10s %11s %12s %12s %12s %6s\n", "category", "object", "cand/s",
              "shake/s", "steps/s", "bare steps/s", "ratio", "shakes");
  std::vector<double> shake_rates, ratios;
  std::vector<const objects::ObjectModel*> chosen;
  for (const auto& [category, object] : first_of) {
    const CategoryFigures f = measure_object(*object, config, per_object);
    const double steps_per_s = f.steps / std::max(f.shake_s, 1e-9);
    const double shake_rate = f.shake_tests / std::max(f.shake_s, 1e-9);
    const double ratio = steps_per_s / f.bare_steps_per_s;
    shake_rates.push_back(shake_rate);
    ratios.push_back(ratio);
    chosen.push_back(object);
    std::printf("%-12s %-14s %10.0f %11.1f %12.0f %12.0f %12.3f %6d\n", category.c_str(),
                f.object.c_str(), f.candidates / f.candidate_s, shake_rate, steps_per_s,
                f.bare_steps_per_s, ratio, f.shake_tests);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  std::printf("median over categories: %.1f shake tests/s per core, labeler/bare step ratio %.3f\n",
              median(shake_rates), median(ratios));

  // Thread scaling on the chosen objects: the same grasps on 1 and on threads_max threads.
  std::vector<objects::ObjectModel> subset;
  for (const auto* o : chosen) subset.push_back(*o);
  sim::Labeler labeler(subset, config);
  labeler.label_range(0, std::min<std::uint64_t>(labeler.total_grasps(), 24));  // compile first
  double one_thread_s = 0;
  for (int threads = 1; threads <= threads_max; ++threads) {
    double elapsed = 0;
    tbb::task_arena(threads).execute([&] {
      const auto start = Clock::now();
      labeler.label_range(0, labeler.total_grasps());
      elapsed = seconds_since(start);
    });
    if (threads == 1) one_thread_s = elapsed;
    std::printf("%d thread%s: %.0f candidates/s, speed-up %.2f\n", threads, threads > 1 ? "s" : "",
                labeler.total_grasps() / elapsed, one_thread_s / elapsed);
  }
  std::printf("peak memory: %.0f MB\n", resource_usage().peak_memory_mb);
}

}  // namespace

void add_perf_command(CLI::App& app) {
  CLI::App* perf = app.add_subcommand(
      "perf",
      "Speed measurements that print their figures (the quality benchmark is 'graspflow bench')");
  perf->require_subcommand(1);
  struct Options {
    ObjectSource objects;
    int per_object = 200;
    int threads_max = 2;
  };
  auto options = std::make_shared<Options>();
  CLI::App* label = perf->add_subcommand(
      "label", "Labeler vs a bare mj_step loop on the same model, per category; thread scaling");
  add_object_source_options(*label, options->objects);
  label->add_option("--grasps-per-object,-n", options->per_object, "Candidates per object")
      ->check(PositiveInteger);
  label->add_option("--threads-max", options->threads_max, "Measure 1..N threads")
      ->check(PositiveInteger);
  label->callback([options] {
    run_guarded("perf label", [&] {
      run_label_perf(options->objects, options->per_object, options->threads_max);
    });
  });
  add_render_perf_commands(*perf);
  add_model_perf_commands(*perf);
}

}  // namespace graspflow::cli
