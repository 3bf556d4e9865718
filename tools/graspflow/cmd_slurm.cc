// graspflow slurm label: labels a dataset as a Slurm job array plus a merge job.
//
// Writes OUT/slurm/{config.yaml,label.sbatch,merge.sbatch} and submits them: array task i runs
// `graspflow label --shard-index i --shard-count N` with the written config, so the union of
// the tasks is exactly the single-machine dataset; the merge job (verify, then merge) depends on
// the whole array (afterok). Re-submitting submits only the tasks that own a missing or bad
// shard, and each task skips its complete shards.
//
// With --acronym DIR --meshes M --out OUT (relabeling ACRONYM files, dataset/acronym_relabel.h):
// OUT/slurm/{config.yaml,label.sbatch,report.sbatch}; task i runs `graspflow label --acronym
// --task-index i --task-count N` (the files k with k % N == i in sorted order), and the report
// job, after the array, runs the same command as a single run: every file is complete by then,
// so it only writes OUT/relabel_report.json over all files (and redoes any a task left).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>

#include "command_config.h"
#include "commands.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/dataset/acronym_relabel.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/dataset/shard_tools.h"
#include "graspflow/sim/labeler.h"

namespace graspflow::cli {
namespace {

struct SlurmLabelOptions {
  ObjectSource objects;
  std::string config_file;
  int grasps_per_object = 0;
  std::int64_t seed = -1;
  int shard_size = 0;
  std::string shards_dir;
  int tasks = 0;
  std::string partition, time, mem, account, qos, job_name = "graspflow-label";
  int cpus_per_task = 1;
  std::vector<std::string> sbatch_args;
  std::string merge_out;  // default OUT/dataset.h5
  bool merge_copy = false, no_merge = false, dry_run = false;
  std::string acronym_dir, meshes_dir, out_dir;  // relabeling ACRONYM files
  bool replace_quality = false;
};

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string find_on_path(const std::string& command) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::filesystem::path candidate =
        std::filesystem::path(dir.empty() ? "." : dir) / command;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return "";
}

// Runs a shell command and returns its standard output; fails on a non-zero exit.
std::string run_capture(const std::string& command) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) fail("slurm", "cannot run {}", command);
  std::string output;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  const int status = ::pclose(pipe);
  if (status != 0) fail("slurm", "'{}' failed (status {}): {}", command, status, output);
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  return output;
}

std::string sbatch_header(const SlurmLabelOptions& o, const std::string& job_name,
                          const std::filesystem::path& log, int cpus) {
  std::string h = "#!/bin/bash\n";
  h += fmt::format("#SBATCH --job-name={}\n", job_name);
  h += fmt::format("#SBATCH --output={}\n", log.string());
  h += fmt::format("#SBATCH --cpus-per-task={}\n", cpus);
  if (!o.partition.empty()) h += fmt::format("#SBATCH --partition={}\n", o.partition);
  if (!o.time.empty()) h += fmt::format("#SBATCH --time={}\n", o.time);
  if (!o.mem.empty()) h += fmt::format("#SBATCH --mem={}\n", o.mem);
  if (!o.account.empty()) h += fmt::format("#SBATCH --account={}\n", o.account);
  if (!o.qos.empty()) h += fmt::format("#SBATCH --qos={}\n", o.qos);
  for (const std::string& arg : o.sbatch_args) h += fmt::format("#SBATCH {}\n", arg);
  return h;
}

// sbatch's path, or "" for a dry run; fails with how to get Slurm when it is not on PATH.
std::string find_sbatch(bool dry_run) {
  if (dry_run) return "";
  std::string sbatch = find_on_path("sbatch");
  if (sbatch.empty())
    fail("slurm label",
         "sbatch not found on PATH: Slurm's client commands are not installed here. Install "
         "them with 'tools/install-deps --slurm' (Debian's slurm-wlm), start a local cluster "
         "with 'tools/slurm-local start', or run this on the cluster's login node; --dry-run "
         "writes the scripts without submitting");
  return sbatch;
}

// Submits the array script for `pending` tasks and then the follow-up script (merge or report)
// after it (afterok), printing the job ids; nothing is submitted for a dry run.
void submit(const SlurmLabelOptions& o, const std::string& sbatch, const std::vector<int>& pending,
            int tasks, const std::filesystem::path& array_script,
            const std::filesystem::path& after_script, const std::string& after_what,
            const std::filesystem::path& after_out) {
  std::string array;
  for (std::size_t i = 0; i < pending.size(); ++i)
    array += (i ? "," : "") + std::to_string(pending[i]);
  std::printf("%zu of %d tasks to run%s\n", pending.size(), tasks,
              pending.empty() ? " (all complete)" : "");
  std::printf("wrote %s and %s\n", array_script.c_str(), after_script.c_str());
  if (o.dry_run) {
    if (!pending.empty())
      std::printf("submit with: sbatch --array=%s %s\n", array.c_str(), array_script.c_str());
    return;
  }
  std::string label_job;
  if (!pending.empty()) {
    label_job = run_capture(fmt::format("{} --parsable --array={} {}", quote(sbatch), array,
                                        quote(array_script.string())));
    label_job = label_job.substr(0, label_job.find(';'));  // "jobid;cluster"
    std::printf("submitted label array job %s (tasks %s)\n", label_job.c_str(), array.c_str());
  }
  if (!o.no_merge) {
    const std::string dependency =
        label_job.empty() ? "" : fmt::format(" --dependency=afterok:{}", label_job);
    std::string job = run_capture(
        fmt::format("{} --parsable{} {}", quote(sbatch), dependency, quote(after_script.string())));
    job = job.substr(0, job.find(';'));
    std::printf("submitted %s job %s%s -> %s\n", after_what.c_str(), job.c_str(),
                label_job.empty() ? "" : (" (after " + label_job + " succeeds)").c_str(),
                after_out.c_str());
  }
  std::fflush(stdout);
}

sim::LabelConfig slurm_config(const SlurmLabelOptions& o) {
  // As `label --acronym`: the ACRONYM preset (FleX's robust labels) unless --config says.
  CommandConfig<sim::LabelConfig> given(
      o.config_file, o.acronym_dir.empty() ? sim::LabelConfig{} : sim::acronym_label_config());
  if (o.grasps_per_object > 0) {
    given->grasps_per_object = o.grasps_per_object;
    given.set_by("grasps_per_object", "--grasps-per-object");
  }
  if (o.seed >= 0) {
    given->seed = static_cast<std::uint64_t>(o.seed);
    given.set_by("seed", "--seed");
  }
  if (o.shard_size > 0) {
    given->shards.shard_size = o.shard_size;
    given.set_by("shards.shard_size", "--shard-size");
  }
  return given.check();
}

// slurm label --acronym: a job array over the files and a report job after it.
void run_slurm_relabel(const SlurmLabelOptions& o) {
  if (o.meshes_dir.empty() || o.out_dir.empty())
    fail("slurm label", "--acronym needs --meshes DIR and --out DIR");
  if (!o.shards_dir.empty() || !o.objects.dir.empty() || !o.objects.mesh.empty() ||
      o.grasps_per_object > 0 || o.shard_size > 0 || !o.merge_out.empty() || o.merge_copy)
    fail("slurm label",
         "--acronym relabels the files' own grasps on their own meshes: --shards, --objects, "
         "--mesh, -n, --shard-size, --merge-out and --merge-copy do not apply");
  const sim::LabelConfig config = slurm_config(o);
  const std::filesystem::path acronym = std::filesystem::absolute(o.acronym_dir).lexically_normal();
  const std::filesystem::path meshes = std::filesystem::absolute(o.meshes_dir).lexically_normal();
  const std::filesystem::path out = std::filesystem::absolute(o.out_dir).lexically_normal();
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe");
  const std::vector<std::filesystem::path> files = dataset::list_acronym_files(acronym);
  std::error_code ec;
  if (std::filesystem::exists(out, ec) && std::filesystem::equivalent(out, acronym, ec))
    fail("--out", "{} is the --acronym folder: the outputs would replace their inputs",
         out.string());
  if (static_cast<std::size_t>(o.tasks) > files.size())
    fail("slurm label",
         "--tasks {} is larger than the {} ACRONYM files of {}: use at most {} tasks", o.tasks,
         files.size(), acronym.string(), files.size());
  const std::string sbatch = find_sbatch(o.dry_run);

  const std::filesystem::path slurm_dir = out / "slurm";
  require_writable_dir(slurm_dir, true);
  const std::filesystem::path config_path = slurm_dir / "config.yaml";
  const std::string config_yaml = config_to_yaml(config);
  write_file_atomically(config_path, config_yaml);

  const std::string command =
      fmt::format("{} label --acronym {} --meshes {} --out {} --config {}{}", quote(self.string()),
                  quote(acronym.string()), quote(meshes.string()), quote(out.string()),
                  quote(config_path.string()), o.replace_quality ? " --replace-quality" : "");
  std::string label_script =
      sbatch_header(o, o.job_name, slurm_dir / "label-%A_%a.out", o.cpus_per_task);
  label_script += fmt::format("#SBATCH --array=0-{}\n", o.tasks - 1);
  label_script += fmt::format(
      "# Written by 'graspflow slurm label --acronym'. Task i relabels the files k (sorted by\n"
      "# name) with k % {} == i; complete outputs are skipped, so re-submitting resumes.\n",
      o.tasks);
  label_script += "set -euo pipefail\n";
  label_script += fmt::format(
      "exec {} --task-index \"$SLURM_ARRAY_TASK_ID\" --task-count {} --threads "
      "\"${{SLURM_CPUS_PER_TASK:-{}}}\"\n",
      command, o.tasks, o.cpus_per_task);
  write_file_atomically(slurm_dir / "label.sbatch", label_script);

  std::string report_script =
      sbatch_header(o, o.job_name + "-report", slurm_dir / "report-%j.out", o.cpus_per_task);
  report_script +=
      "# Written by 'graspflow slurm label --acronym': runs after the array succeeds; every\n"
      "# output is complete then, so this writes relabel_report.json over all files.\n";
  report_script += "set -euo pipefail\n";
  report_script += fmt::format("exec {} --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" --quiet\n",
                               command, o.cpus_per_task);
  write_file_atomically(slurm_dir / "report.sbatch", report_script);

  // Tasks owning a file whose output is not complete (a re-submission runs only those).
  std::vector<int> pending;
  for (int task = 0; task < o.tasks; ++task)
    for (const std::filesystem::path& input : dataset::task_files(files, task, o.tasks))
      if (!dataset::relabel_output_problem(input, out / input.filename(), meshes, config_yaml)
               .empty()) {
        pending.push_back(task);
        break;
      }
  std::printf("%s: %zu ACRONYM files of %s, ", out.c_str(), files.size(), acronym.c_str());
  submit(o, sbatch, pending, o.tasks, slurm_dir / "label.sbatch", slurm_dir / "report.sbatch",
         "report", out / "relabel_report.json");
}

void run_slurm_label(SlurmLabelOptions o) {
  if (!o.acronym_dir.empty()) return run_slurm_relabel(o);
  if (o.shards_dir.empty()) fail("slurm label", "give --shards DIR (or --acronym DIR)");
  if (!o.meshes_dir.empty() || !o.out_dir.empty() || o.replace_quality)
    fail("slurm label", "--meshes, --out and --replace-quality are for --acronym runs");
  const sim::LabelConfig config = slurm_config(o);

  // Tasks run elsewhere: every path they see is absolute.
  if (!o.objects.dir.empty()) o.objects.dir = std::filesystem::absolute(o.objects.dir).string();
  if (!o.objects.mesh.empty()) o.objects.mesh = std::filesystem::absolute(o.objects.mesh).string();
  const std::filesystem::path out = std::filesystem::absolute(o.shards_dir).lexically_normal();
  const std::filesystem::path merge_out =
      o.merge_out.empty() ? out / "dataset.h5" : std::filesystem::absolute(o.merge_out);
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe");

  std::vector<objects::ObjectModel> objects = load_objects(o.objects);
  check_shard_plan(objects.size(), config.grasps_per_object, config.shards.shard_size);
  sim::Labeler labeler(std::move(objects), config);
  const std::uint64_t shard_size = static_cast<std::uint64_t>(config.shards.shard_size);
  const auto shard_count =
      static_cast<std::int64_t>((labeler.total_grasps() + shard_size - 1) / shard_size);
  if (o.tasks > shard_count)
    fail("slurm label",
         "--tasks {} is larger than the dataset's {} shards ({} grasps in shards "
         "of {}): use at most {} tasks or a smaller --shard-size",
         o.tasks, shard_count, labeler.total_grasps(), shard_size, shard_count);

  const std::string sbatch = find_sbatch(o.dry_run);

  dataset::claim_folder(out,
                        dataset::plan_dataset(labeler));  // refuses a folder of another dataset
  const std::filesystem::path slurm_dir = out / "slurm";
  require_writable_dir(slurm_dir, true);
  const std::filesystem::path config_path = slurm_dir / "config.yaml";
  write_file_atomically(config_path, config_to_yaml(config));

  std::string objects_args =
      !o.objects.dir.empty()
          ? "--objects " + quote(o.objects.dir)
          : fmt::format("--mesh {} --scale {}", quote(o.objects.mesh), o.objects.scale);
  std::string label_script =
      sbatch_header(o, o.job_name, slurm_dir / "label-%A_%a.out", o.cpus_per_task);
  label_script += fmt::format("#SBATCH --array=0-{}\n", o.tasks - 1);
  label_script +=
      "# Written by 'graspflow slurm label'. Task i labels the shards s with\n"
      "# s % " +
      std::to_string(o.tasks) + " == i; complete shards are skipped, so re-submitting resumes.\n";
  label_script += "set -euo pipefail\n";
  label_script += fmt::format(
      "exec {} label {} --config {} --shards {} --shard-index \"$SLURM_ARRAY_TASK_ID\" "
      "--shard-count {} --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\"\n",
      quote(self.string()), objects_args, quote(config_path.string()), quote(out.string()), o.tasks,
      o.cpus_per_task);
  write_file_atomically(slurm_dir / "label.sbatch", label_script);

  std::string merge_script = sbatch_header(o, o.job_name + "-merge", slurm_dir / "merge-%j.out", 1);
  merge_script += "# Written by 'graspflow slurm label': runs after the label array succeeds.\n";
  merge_script += "set -euo pipefail\n";
  merge_script += fmt::format("{} verify --shards {}\n", quote(self.string()), quote(out.string()));
  merge_script +=
      fmt::format("exec {} merge --shards {} --out {} --force{}\n", quote(self.string()),
                  quote(out.string()), quote(merge_out.string()), o.merge_copy ? " --copy" : "");
  write_file_atomically(slurm_dir / "merge.sbatch", merge_script);

  // Tasks owning a missing or bad shard (a re-submission runs only those).
  const dataset::DatasetPlan plan = dataset::read_dataset_plan(out);
  std::vector<int> pending;
  for (int task = 0; task < o.tasks; ++task)
    for (std::int64_t s = task; s < shard_count; s += o.tasks) {
      const auto path = dataset::shard_path(out, s);
      if (!std::filesystem::exists(path) ||
          !dataset::shard_problem(path, dataset::expected_shard(plan, s)).empty()) {
        pending.push_back(task);
        break;
      }
    }
  std::printf("%s: %lld shards, ", out.c_str(), static_cast<long long>(shard_count));
  submit(o, sbatch, pending, o.tasks, slurm_dir / "label.sbatch", slurm_dir / "merge.sbatch",
         "merge", merge_out);
}

}  // namespace

void add_slurm_command(CLI::App& app) {
  CLI::App* slurm = app.add_subcommand("slurm", "Run graspflow commands as Slurm jobs");
  slurm->require_subcommand(1);
  auto o = std::make_shared<SlurmLabelOptions>();
  CLI::App* cmd = slurm->add_subcommand(
      "label",
      "Label a dataset as a Slurm job array (task i: --shard-index i --shard-count N) and a merge "
      "job after it; re-submitting runs only the tasks with missing shards");
  add_object_source_options(*cmd, o->objects);
  cmd->add_option("--config", o->config_file,
                  "Label config YAML (default: configs/label.yaml's values; with --acronym the "
                  "ACRONYM preset, configs/label-acronym.yaml)")
      ->check(ExistingFile);
  cmd->add_option("--grasps-per-object,-n", o->grasps_per_object, "Candidates per object")
      ->check(PositiveInteger);
  cmd->add_option("--seed", o->seed, "Random seed")->check(NonNegativeInteger);
  cmd->add_option("--shard-size", o->shard_size, "Grasps per shard")->check(PositiveInteger);
  cmd->add_option("--shards", o->shards_dir, "Output folder of shards (shared filesystem)");
  cmd->add_option(
         "--acronym", o->acronym_dir,
         "Instead of a dataset: relabel the ACRONYM files (*.h5) of this folder, as "
         "'graspflow label --acronym' does, each array task a share of the files (--task-index), "
         "then a report job")
      ->check(ExistingDirectory);
  cmd->add_option("--meshes", o->meshes_dir,
                  "With --acronym: the folder the files' /object/file paths are relative to")
      ->check(ExistingDirectory);
  cmd->add_option("--out", o->out_dir,
                  "With --acronym: the relabeled files' folder (shared filesystem)");
  cmd->add_flag("--replace-quality", o->replace_quality,
                "With --acronym: replace a mujoco quality group the inputs already have");
  cmd->add_option("--tasks", o->tasks,
                  "Array tasks (at most the number of shards, or of ACRONYM files)")
      ->required()
      ->check(PositiveInteger);
  cmd->add_option("--cpus-per-task,-c", o->cpus_per_task,
                  "CPUs per task; the labeler's threads follow SLURM_CPUS_PER_TASK")
      ->check(PositiveInteger);
  cmd->add_option("--partition,-p", o->partition, "sbatch --partition");
  cmd->add_option("--time,-t", o->time, "sbatch --time (per task)");
  cmd->add_option("--mem", o->mem, "sbatch --mem (per task)");
  cmd->add_option("--account,-A", o->account, "sbatch --account");
  cmd->add_option("--qos", o->qos, "sbatch --qos");
  cmd->add_option("--job-name", o->job_name, "sbatch --job-name (merge job: NAME-merge)");
  cmd->add_option("--sbatch-arg", o->sbatch_args,
                  "Any other sbatch option, e.g. --sbatch-arg=--exclusive (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--merge-out", o->merge_out, "Merged file (default: SHARDS/dataset.h5)");
  cmd->add_flag("--merge-copy", o->merge_copy, "Merge into a self-contained file (--copy)");
  cmd->add_flag("--no-merge", o->no_merge,
                "Do not submit the merge job (with --acronym: the report job)");
  cmd->add_flag("--dry-run", o->dry_run, "Write the sbatch scripts, do not submit");
  cmd->callback([o] { run_guarded("slurm label", [&] { run_slurm_label(*o); }); });
}

}  // namespace graspflow::cli
