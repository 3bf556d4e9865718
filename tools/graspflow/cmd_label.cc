// graspflow label: labels grasps with the shake test into HDF5 shards, or labels given poses.
#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>

#include "command_config.h"
#include "commands.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"
#include "graspflow/dataset/acronym_relabel.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/dataset/trial_trace.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/render/trace_sheet.h"
#include "graspflow/sim/grasp_checks.h"
#include "resource_usage.h"

namespace graspflow::cli {
namespace {

struct LabelOptions {
  ObjectSource objects;
  std::string config_file;
  int grasps_per_object = 0;  // 0: from the config
  std::uint64_t seed = 0;
  bool seed_given = false;  // else from the config
  int shard_size = 0;
  std::string shards_dir;
  int threads = 0;
  int shard_index = 0, shard_count = 1;
  std::string poses_file, object_name, out_file;
  std::vector<int> trace;               // pose indices to trace
  std::string trace_dir;                // default: the folder of out_file
  std::string acronym_dir, meshes_dir;  // --acronym DIR --meshes DIR
  int task_index = 0, task_count = 1;
  bool replace_quality = false;
  bool quiet = false;
};

// Re-runs the labeled trial of pose `k` with a recorder and writes DIR/trace-K.h5 and .png. The
// trial is deterministic, so the re-run must reproduce the label; anything else is a bug.
void trace_grasp(const objects::ObjectModel& object, const sim::LabelConfig& config,
                 const std::string& poses_file, int k, const sim::GraspRecord& record,
                 const std::filesystem::path& dir) {
  const sim::World world(object, config.world);
  const sim::GraspChecker checker(world);
  const sim::ShakeTest test(config.shake);
  sim::WorldData data(world);
  dataset::TrialRecorder recorder;
  // The whole robust label again (config robust), the recorder on replica 0: the nominal trial.
  const sim::RobustLabel label = sim::label_grasp_robust(
      checker, test, config.robust, data, record.X_OG,
      {config.seed, 0, static_cast<std::uint64_t>(record.grasp_index)}, &recorder);
  if (label.result.outcome != record.result.outcome || label.result.steps != record.result.steps ||
      label.successes != record.replica_successes || label.trials != record.replica_trials)
    fail(fmt::format("{} pose {}", poses_file, k),
         "the traced re-run gave {} in {} steps ({} of {} replicas held), the label {} in {} "
         "steps ({} of {}) (the trial is not deterministic: a bug)",
         sim::outcome_name(label.result.outcome), label.result.steps, label.successes, label.trials,
         sim::outcome_name(record.result.outcome), record.result.steps, record.replica_successes,
         record.replica_trials);
  // The trace is of the nominal trial: its own outcome, beside the grasp's label.
  const sim::TrialResult& result = label.nominal;
  const std::string replicas =
      config.robust.replicas > 1
          ? fmt::format(" (the nominal trial; label {}: {} of {} replicas held)",
                        sim::outcome_name(record.result.outcome), record.replica_successes,
                        record.replica_trials)
          : "";
  const dataset::TrialTrace& trace = recorder.trace();
  const std::filesystem::path h5_path = dir / fmt::format("trace-{}.h5", k);
  const std::filesystem::path png_path = dir / fmt::format("trace-{}.png", k);
  dataset::TraceMetadata meta;
  meta.grasp_index = k;
  meta.object_name = object.name;
  meta.result = result;
  meta.X_OG = record.X_OG;
  meta.motions = config.shake.motions;
  meta.config_yaml = config_to_yaml(config);
  meta.seed = config.seed;
  dataset::write_trial_trace(h5_path, trace, meta);
  render::write_png(png_path, render::render_trace_sheet(object, trace, record.X_OG, result,
                                                         config.shake.motions));
  if (trace.steps() == 0) {
    std::printf("trace %d: %s (the geometric checks rejected the pose; not simulated) -> %s, %s\n",
                k, sim::outcome_name(result.outcome), h5_path.c_str(), png_path.c_str());
    return;
  }
  std::printf(
      "trace %d: %s%s; object moved %.1f mm / %.1f deg while closing; max penetration %.2f mm; "
      "final width %.1f mm; %zu steps -> %s, %s\n",
      k, sim::outcome_name(result.outcome), replicas.c_str(), 1000 * result.closing_linear_m,
      result.closing_angular_rad * 180 / std::numbers::pi, 1000 * trace.max_penetration_m(),
      1000 * result.final_width_m, trace.steps(), h5_path.c_str(), png_path.c_str());
}

void print_summary(const dataset::LabelRunSummary& s, int threads, int robust_replicas) {
  std::printf("labeled %llu grasps in %.1f s (%d threads): %.0f grasps/s, %.0f shake tests/s\n",
              static_cast<unsigned long long>(s.grasps_labeled), s.wall_s, threads,
              s.grasps_labeled / std::max(s.wall_s, 1e-9),
              s.shake_tests / std::max(s.wall_s, 1e-9));
  const ResourceUsage usage = resource_usage();
  std::printf("resources: %.1f s of CPU (%.2f cores), peak memory %.0f MB\n", usage.cpu_s,
              usage.cpu_s / std::max(s.wall_s, 1e-9), usage.peak_memory_mb);
  std::printf("shards: %lld written, %lld already complete, %lld in the dataset\n",
              static_cast<long long>(s.shards_written), static_cast<long long>(s.shards_skipped),
              static_cast<long long>(s.shard_count));
  if (s.grasps_labeled == 0) return;
  if (robust_replicas > 1)
    std::printf(
        "robust labels: %llu replicas run for the %llu grasps past the checks (%.2f per grasp of "
        "up to %d), %llu of them shake-tested\n",
        static_cast<unsigned long long>(s.replica_trials),
        static_cast<unsigned long long>(s.grasps_with_replicas),
        static_cast<double>(s.replica_trials) /
            static_cast<double>(std::max<std::uint64_t>(s.grasps_with_replicas, 1)),
        robust_replicas, static_cast<unsigned long long>(s.shake_tests));
  std::printf("%-14s %10s %7s\n", "outcome", "grasps", "share");
  for (int i = 0; i < sim::kOutcomeCount; ++i)
    std::printf("%-14s %10llu %6.1f%%\n", sim::outcome_name(static_cast<sim::Outcome>(i)),
                static_cast<unsigned long long>(s.outcome_counts[static_cast<std::size_t>(i)]),
                100.0 * s.outcome_counts[static_cast<std::size_t>(i)] / s.grasps_labeled);
  std::printf("%-14s %10s %9s\n", "category", "grasps", "positive");
  for (const auto& [category, counts] : s.held_by_category)
    std::printf("%-14s %10llu %8.1f%%\n", category.c_str(),
                static_cast<unsigned long long>(counts.second),
                100.0 * counts.first / std::max<std::uint64_t>(counts.second, 1));
}

// The per-file table of a relabeling run.
void print_relabel_summary(const dataset::RelabelSummary& s, int threads) {
  std::printf("%-40s %-10s %8s %7s %8s  %s\n", "file", "status", "grasps", "held", "time",
              "reason");
  for (const dataset::RelabelFileResult& f : s.files) {
    const std::string held =
        f.status == dataset::RelabelStatus::kFailed || f.grasps == 0
            ? "-"
            : fmt::format("{:.1f}%", 100.0 * static_cast<double>(f.held) / f.grasps);
    std::printf("%-40s %-10s %8llu %7s %7.1fs  %s\n", f.file.c_str(),
                dataset::relabel_status_name(f.status), static_cast<unsigned long long>(f.grasps),
                held.c_str(), f.seconds, f.reason.c_str());
  }
  std::printf(
      "relabeled %zu files (%llu grasps) in %.1f s (%d threads, %.0f grasps/s); %zu already "
      "complete, %zu failed; report %s\n",
      s.count(dataset::RelabelStatus::kRelabeled),
      static_cast<unsigned long long>(s.grasps_labeled), s.wall_s, threads,
      s.grasps_labeled / std::max(s.wall_s, 1e-9), s.count(dataset::RelabelStatus::kComplete),
      s.count(dataset::RelabelStatus::kFailed), s.report.c_str());
}

// label --acronym: relabels a folder of ACRONYM files (dataset/acronym_relabel.h). Exit 0 when any
// file is relabeled or complete (a warning counts the failed ones), 1 when none is.
void run_relabel(const LabelOptions& options, const sim::LabelConfig& config, int threads) {
  if (options.meshes_dir.empty()) fail("--acronym", "needs --meshes DIR (the meshes' root)");
  if (!options.objects.dir.empty() || !options.objects.mesh.empty() ||
      !options.object_name.empty() || !options.trace.empty())
    fail("--acronym",
         "takes each file's object from its /object group and --meshes: --objects, --mesh, "
         "--object and --trace do not apply");
  if (options.out_file.empty()) fail("--acronym", "needs --out DIR (the relabeled files' folder)");
  if (options.task_index >= options.task_count)
    fail("--task-index", "{} is not below --task-count {}", options.task_index, options.task_count);
  dataset::RelabelOptions relabel;
  relabel.acronym_dir = options.acronym_dir;
  relabel.meshes_dir = options.meshes_dir;
  relabel.out_dir = options.out_file;
  relabel.task_index = options.task_index;
  relabel.task_count = options.task_count;
  relabel.replace_quality = options.replace_quality;
  relabel.progress = !options.quiet;
  relabel.threads = threads;
  dataset::RelabelSummary summary;
  with_flag_names(
      {{"task_index", "--task-index"}, {"task_count", "--task-count"}, {"out_dir", "--out"}},
      [&] { summary = dataset::relabel_acronym(config, relabel); });
  print_relabel_summary(summary, threads);
  const std::size_t failed = summary.count(dataset::RelabelStatus::kFailed);
  if (failed == summary.files.size())
    fail(options.acronym_dir, "none of its {} files could be relabeled (see {})", failed,
         summary.report.string());
  if (failed > 0)
    std::fprintf(stderr, "graspflow label: warning: %zu of %zu files failed (reasons in %s)\n",
                 failed, summary.files.size(), summary.report.c_str());
}

void run_label(const LabelOptions& options) {
  // --acronym compares with FleX's labels: FleX's robust labels unless a config says otherwise.
  CommandConfig<sim::LabelConfig> given(options.config_file, options.acronym_dir.empty()
                                                                 ? sim::LabelConfig{}
                                                                 : sim::acronym_label_config());
  if (options.grasps_per_object > 0) {
    given->grasps_per_object = options.grasps_per_object;
    given.set_by("grasps_per_object", "--grasps-per-object");
  }
  if (options.seed_given) {
    given->seed = options.seed;
    given.set_by("seed", "--seed");
  }
  if (options.shard_size > 0) {
    given->shards.shard_size = options.shard_size;
    given.set_by("shards.shard_size", "--shard-size");
  }
  const sim::LabelConfig& config = given.check();
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));

  if (!options.acronym_dir.empty()) return run_relabel(options, config, threads);
  if (options.poses_file.empty() && !options.trace.empty())
    fail("--trace", "needs --poses FILE (traces are of given poses)");
  if (!options.poses_file.empty()) {
    // Given poses on one object.
    if (options.out_file.empty()) fail("label", "--poses needs --out FILE.h5");
    // A shard names each row's object: only the rows of the object labeled are taken, and a
    // file of several objects needs --object (refused first, naming the objects it holds).
    bool names_objects = false;
    std::vector<Pose> poses =
        objects::read_object_poses(options.poses_file, options.object_name, &names_objects);
    std::vector<objects::ObjectModel> one{load_one_object(options.objects, options.object_name)};
    if (names_objects && one[0].name != options.object_name)  // --mesh, or a set of one object
      poses = objects::read_object_poses(options.poses_file, one[0].name);
    if (poses.empty()) fail(options.poses_file, "holds no grasp poses");
    for (int k : options.trace)
      if (k < 0 || k >= static_cast<int>(poses.size()))
        fail("--trace", "pose index {} is out of range: {} holds {} poses (indices 0..{})", k,
             options.poses_file, poses.size(), poses.size() - 1);
    AtomicOutput check(options.out_file);  // fails early on an unwritable destination
    const std::filesystem::path trace_dir =
        !options.trace_dir.empty() ? std::filesystem::path(options.trace_dir)
                                   : std::filesystem::absolute(options.out_file).parent_path();
    if (!options.trace.empty()) require_writable_dir(trace_dir, true);
    sim::Labeler labeler(one, config);
    Progress progress("label poses", poses.size(), !options.quiet);
    const auto records = labeler.label_poses(0, poses, sim::count_outcomes(progress));
    progress.finish();
    dataset::write_shard(options.out_file, records, one,
                         {config_to_yaml(config), config.seed, 0, 1, 0},
                         config.shards.deflate_level);
    std::size_t held = 0, trials = 0, shaken = 0;
    for (const auto& r : records) {
      held += r.result.held();
      trials += static_cast<std::size_t>(r.replica_trials);
      shaken += r.replica_trials > 0;
    }
    std::printf("labeled %zu given poses on %s: %zu held (%.1f%%), written to %s\n", records.size(),
                one[0].name.c_str(), held, 100.0 * held / records.size(), options.out_file.c_str());
    if (config.robust.replicas > 1)
      std::printf(
          "robust labels: %zu replicas run for the %zu poses past the checks (up to %d "
          "each)\n",
          trials, shaken, config.robust.replicas);
    for (int k : options.trace)
      trace_grasp(one[0], config, options.poses_file, k, records[static_cast<std::size_t>(k)],
                  trace_dir);
    return;
  }
  if (options.shards_dir.empty()) fail("label", "give --shards DIR (or --poses FILE --out FILE)");
  // --object NAME labels that one object of the set (as with --poses); otherwise all of them.
  std::vector<objects::ObjectModel> objects =
      options.object_name.empty()
          ? load_objects(options.objects)
          : std::vector{load_one_object(options.objects, options.object_name)};
  check_shard_plan(objects.size(), config.grasps_per_object, config.shards.shard_size);
  sim::Labeler labeler(std::move(objects), config);
  dataset::LabelRunSummary summary;
  with_flag_names({{"task_index", "--shard-index"}, {"task_count", "--shard-count"}}, [&] {
    summary = dataset::label_dataset(
        labeler, {options.shards_dir, options.shard_index, options.shard_count, !options.quiet});
  });
  print_summary(summary, threads, config.robust.replicas);
}

}  // namespace

void check_shard_plan(std::size_t object_count, std::uint64_t grasps_per_object,
                      std::uint64_t shard_size) {
  const std::uint64_t total = grasps_per_object * object_count;  // at most 1e8 x a set's size
  const std::uint64_t shards = (total + shard_size - 1) / shard_size;
  if (shards > kMaxShards)
    fail("--shard-size",
         "{} objects x {} grasps in shards of {} would be {} shards, more than {}: give a larger "
         "--shard-size (or shards.shard_size)",
         object_count, grasps_per_object, shard_size, shards, kMaxShards);
}

void add_label_command(CLI::App& app) {
  auto options = std::make_shared<LabelOptions>();
  CLI::App* cmd = app.add_subcommand(
      "label",
      "Label grasps with the MuJoCo shake test into HDF5 shards (resumable), or label given "
      "poses");
  add_object_source_options(*cmd, options->objects);
  cmd->add_option("--config", options->config_file,
                  "Label config YAML (default: built-in, as configs/label.yaml; with --acronym "
                  "the ACRONYM preset, as configs/label-acronym.yaml: FleX's robust labels, 5 "
                  "perturbed replicas per grasp, held when half hold)")
      ->check(ExistingFile);
  CLI::Option* per_object = cmd->add_option("--grasps-per-object,-n", options->grasps_per_object,
                                            "Candidates per object (overrides the config)")
                                ->check(PositiveInteger);
  CLI::Option* seed =
      cmd->add_option("--seed", options->seed, "Random seed (overrides the config)");
  CLI::Option* shard_size = cmd->add_option("--shard-size", options->shard_size,
                                            "Grasps per shard (overrides the config)")
                                ->check(PositiveInteger);
  CLI::Option* shards =
      cmd->add_option("--shards", options->shards_dir,
                      "Output folder of shards; rerunning resumes, skipping complete shards");
  cmd->add_option("--threads,-j", options->threads, "Worker threads (default: all cores)")
      ->check(PositiveInteger);
  CLI::Option* shard_index =
      cmd->add_option("--shard-index", options->shard_index,
                      "Label only shards s with s % shard-count == shard-index (cluster tasks)")
          ->check(NonNegativeInteger);
  CLI::Option* shard_count =
      cmd->add_option("--shard-count", options->shard_count, "Number of tasks sharing the dataset")
          ->check(PositiveInteger);
  CLI::Option* poses =
      cmd->add_option("--poses", options->poses_file,
                      "Label these poses instead (graspflow grasp file, shard or ACRONYM file; a "
                      "file of several objects' grasps needs --object)")
          ->check(ExistingFile);
  // Options of a dataset run mean nothing with --poses: refused rather than ignored.
  for (CLI::Option* dataset_option : {shards, per_object, shard_size, shard_index, shard_count})
    poses->excludes(dataset_option);
  cmd->add_option("--object", options->object_name,
                  "With --objects: label only this object of the set (with --poses: which object)");
  cmd->add_option("--out", options->out_file,
                  "With --poses: output file (shard layout); with --acronym: output folder");
  CLI::Option* acronym =
      cmd->add_option("--acronym", options->acronym_dir,
                      "Relabel every ACRONYM file (*.h5) of this folder: each is written to --out "
                      "unchanged plus a grasps/qualities/mujoco group (resumable; see "
                      "docs/comparing-and-relabeling.md); without --config, with the ACRONYM "
                      "preset (configs/label-acronym.yaml, `graspflow config label-acronym`)")
          ->check(ExistingDirectory);
  CLI::Option* meshes =
      cmd->add_option("--meshes", options->meshes_dir,
                      "With --acronym: the folder the files' /object/file paths are relative to")
          ->check(ExistingDirectory);
  CLI::Option* task_index =
      cmd->add_option("--task-index", options->task_index,
                      "With --acronym: relabel only files k (sorted by name) with k % task-count "
                      "== task-index (cluster tasks)")
          ->check(NonNegativeInteger);
  CLI::Option* task_count = cmd->add_option("--task-count", options->task_count,
                                            "With --acronym: number of tasks sharing the files")
                                ->check(PositiveInteger);
  CLI::Option* replace =
      cmd->add_flag("--replace-quality", options->replace_quality,
                    "With --acronym: relabel files that already have a mujoco quality group, "
                    "replacing it (otherwise they are refused)");
  for (CLI::Option* other : {shards, per_object, shard_size, shard_index, shard_count, poses})
    acronym->excludes(other);
  for (CLI::Option* needs_acronym : {meshes, task_index, task_count, replace})
    needs_acronym->needs(acronym);
  cmd->add_option("--trace", options->trace,
                  "With --poses: also write a trial trace (HDF5) and contact sheet (PNG) of "
                  "these pose indices")
      ->expected(1, -1);
  cmd->add_option("--trace-dir", options->trace_dir,
                  "Folder of trace-K.h5 / trace-K.png (default: the folder of --out)");
  cmd->add_flag("--quiet,-q", options->quiet, "No progress display");
  cmd->callback([options, seed] {
    options->seed_given = seed->count() > 0;
    run_guarded("label", [&] { run_label(*options); });
  });
}

}  // namespace graspflow::cli
