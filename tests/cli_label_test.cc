// graspflow label and export as a user runs them: bad input is one clear message, a non-zero
// exit and no shard; a run's summary and resume.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "graspflow/core/h5.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "test_support.h"

namespace graspflow::sim {
namespace {

using namespace graspflow::dataset;  // the files labeling writes

using graspflow::testing::read_bytes;
using graspflow::testing::run_graspflow;
using graspflow::testing::TempDir;
namespace fs = std::filesystem;

// A two-object set on disk.
void write_small_set(const fs::path& dir) {
  objects::ObjectModel box = objects::make_box_object("box_a", Vec3(0.05, 0.04, 0.06));
  box.category = "box";
  objects::ObjectModel can = objects::make_cylinder_object("can_a", 0.03, 0.1, 24);
  can.category = "cylinder";
  objects::write_object_set({box, can}, dir);
}

bool has_shards(const fs::path& dir) {
  if (!fs::exists(dir)) return false;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".h5") return true;
  return false;
}

TEST(LabelCommand, LabelsResumesAndSummarises) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string args = fmt::format("label --objects {} -n 24 --shard-size 16 --shards {} -q",
                                       (tmp / "objects").string(), (tmp / "shards").string());
  std::string err, out;
  ASSERT_EQ(run_graspflow(args, &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "labeled 48 grasps");
  EXPECT_CONTAINS(out, "3 written, 0 already complete, 3 in the dataset");
  EXPECT_CONTAINS(out, "cylinder");
  ASSERT_EQ(run_graspflow(args, &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "0 written, 3 already complete");
  // verify names what makes the dataset: protocol, schema and the config's non-default values.
  ASSERT_EQ(run_graspflow("verify --shards " + (tmp / "shards").string(), &err, &out), 0) << err;
  EXPECT_CONTAINS(out, fmt::format("label protocol {}, 3 of 3 shards good (48 grasps)",
                                   sim::kLabelProtocolVersion));
  EXPECT_CONTAINS(out,
                  "schema graspflow.shard version 1; config: these non-default values:\n"
                  "  grasps_per_object: 24\n  shards:\n    shard_size: 16\n");
  // Export, then label the exported ACRONYM file's poses again: same labels.
  ASSERT_EQ(run_graspflow(fmt::format("export --acronym --shards {} --objects {} --out {}",
                                      (tmp / "shards").string(), (tmp / "objects").string(),
                                      (tmp / "acronym").string()),
                          &err, &out),
            0)
      << err;
  ASSERT_EQ(
      run_graspflow(fmt::format("label --objects {} --object box_a --poses {} --out {} -q",
                                (tmp / "objects").string(), (tmp / "acronym" / "box_a.h5").string(),
                                (tmp / "relabeled.h5").string()),
                    &err, &out),
      0)
      << err;
  EXPECT_CONTAINS(out, "labeled 24 given poses on box_a");
}

// In a log (stderr not a terminal: a cluster job's), progress is a line at intervals with the
// rate, the ETA and the counts per outcome; its last line's counts are the run's.
TEST(LabelCommand, InALogProgressIsALineAtIntervalsWithCountsPerOutcome) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string args = fmt::format("label --objects {} -n 150 --shards {}",
                                       (tmp / "objects").string(), (tmp / "shards").string());
  std::string err, out;
  ASSERT_EQ(run_graspflow(fmt::format("{} -j1", args), &err, &out), 0) << err;
  EXPECT_EQ(err, "") << "the default interval (60 s) is longer than this run: the log stays clean";
  fs::remove_all(tmp / "shards");
  const std::string in_log = "env GRASPFLOW_PROGRESS_INTERVAL_S=0.2 " GRASPFLOW_BIN " " + args;
  const int status = std::system(
      fmt::format("{} -j1 >{} 2>{}", in_log, (tmp / "out").string(), (tmp / "err").string())
          .c_str());
  ASSERT_EQ(status, 0) << read_bytes(tmp / "err");
  err = read_bytes(tmp / "err");
  out = read_bytes(tmp / "out");
  std::vector<std::string> lines;
  for (std::size_t at = 0, end; (end = err.find('\n', at)) != std::string::npos; at = end + 1)
    lines.push_back(err.substr(at, end - at));
  ASSERT_GE(lines.size(), 2u) << err;
  for (const std::string& line : lines) {
    EXPECT_EQ(line.find('\r'), std::string::npos) << "no in-place redraw in a log";
    EXPECT_TRUE(line.starts_with("label ")) << line;
    EXPECT_CONTAINS(line, "/300");
  }
  EXPECT_CONTAINS(lines.front(), "ETA");
  EXPECT_CONTAINS(lines.back(), "300/300");
  EXPECT_CONTAINS(lines.back(), "took");
  for (int k = 0; k < sim::kOutcomeCount; ++k) {
    const std::string name = sim::outcome_name(static_cast<sim::Outcome>(k));
    const std::size_t in_table = out.find("\n" + name + " ");
    ASSERT_NE(in_table, std::string::npos) << out;
    const long long count = std::stoll(out.substr(in_table + 1 + name.size()));
    EXPECT_CONTAINS(lines.back(), fmt::format("  {} {}", name, count));
  }
  // -q: none.
  fs::remove_all(tmp / "shards");
  ASSERT_EQ(
      std::system(fmt::format("{} -j1 -q >/dev/null 2>{}", in_log, (tmp / "err").string()).c_str()),
      0);
  EXPECT_EQ(read_bytes(tmp / "err"), "");
}

TEST(LabelCommand, BadInputIsOneClearErrorAndNoShard) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string objects = (tmp / "objects").string();
  fs::create_directories(tmp / "readonly");
  fs::permissions(tmp / "readonly", fs::perms::owner_read | fs::perms::owner_exec);
  std::ofstream(tmp / "bad.yaml") << "shake:\n  translation_time_s: -1\n";
  std::ofstream(tmp / "unknown.yaml") << "shake:\n  wobble: 1\n";
  std::ofstream(tmp / "zero.yaml") << "shards:\n  shard_size: 0\n";
  std::ofstream(tmp / "poses.h5") << "not an hdf5 file";
  std::ofstream(tmp / "dup.yaml") << "seed: 3\nshards:\n  shard_size: 8\nseed: 4\n";
  const bool root = ::geteuid() == 0;  // root writes into read-only folders
  struct Case {
    std::string args, message;
    bool usage_error = false;  // caught by the option parser (its own exit code and hint line)
  };
  std::vector<Case> cases{
      {"label --objects " + (tmp / "missing").string() + " --shards " + (tmp / "s1").string(),
       "missing", true},
      {"label --objects " + objects + " --config " + (tmp / "bad.yaml").string() + " --shards " +
           (tmp / "s2").string(),
       "bad.yaml:2: shake.translation_time_s: must be >= 0"},
      {"label --objects " + objects + " --config " + (tmp / "unknown.yaml").string() +
           " --shards " + (tmp / "s3").string(),
       "unknown key 'shake.wobble'"},
      {"label --objects " + objects + " --config " + (tmp / "zero.yaml").string() + " --shards " +
           (tmp / "s4").string(),
       "shards.shard_size"},
      {"label --objects " + objects + " --object box_a --poses " + (tmp / "poses.h5").string() +
           " --out " + (tmp / "s5" / "out.h5").string(),
       "poses.h5"},
      {"label --objects " + objects + " -n 4 --shard-count 9 --shards " + (tmp / "s6").string(),
       "--shard-count: 9 is larger than the dataset's 1 shards"},
      {"label --objects " + objects + " --config " + (tmp / "dup.yaml").string() + " --shards " +
           (tmp / "s7").string(),
       "dup.yaml:4: duplicate key 'seed' (first at line 1)"},
      {"label --objects " + objects + " --shards " + (tmp / "s8").string() + " --bogus 3",
       "--bogus", true},
      {"label --objects " + objects + " -n 4 --seed 18446744073709551616 --shards " +
           (tmp / "s9").string(),
       "--seed: 18446744073709551616 is not an integer from 0 to 18446744073709551615", true},
      {"label --objects " + objects + " -n 4 --seed -1 --shards " + (tmp / "s10").string(),
       "--seed: '-1' is not an integer from 0 to", true},
      {"label --objects " + objects + " -n 1e3 --shards " + (tmp / "s11").string(),
       "--grasps-per-object: '1e3' is not a positive integer", true},
      {"label --objects " + objects + " --object box_a --poses " + (tmp / "dup.yaml").string() +
           " --out " + (tmp / "s12" / "out.h5").string() + " --shards " + (tmp / "s12").string(),
       "--shards excludes --poses", true},
      {"label --objects " + objects + " --object box_a --poses " + (tmp / "dup.yaml").string() +
           " --out " + (tmp / "s13" / "out.h5").string() + " -n 5",
       "--grasps-per-object excludes --poses", true},
  };
  if (!root)
    cases.push_back(
        {"label --objects " + objects + " -n 4 --shards " + (tmp / "readonly" / "s").string(),
         "readonly"});
  for (const Case& c : cases) {
    std::string err;
    const int status = run_graspflow(c.args, &err);
    EXPECT_CONTAINS(err, c.message) << c.args;
    if (c.usage_error) {
      EXPECT_EQ(status, 1) << c.args;  // the option parser's errors too (CLI11's own were 105..)
      continue;
    }
    EXPECT_EQ(status, 1) << c.args;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line: " << err;
  }
  for (const char* dir :
       {"s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9", "s10", "s11", "s12", "s13"})
    EXPECT_FALSE(has_shards(tmp / dir));
}

TEST(CommandLine, HelpAndVersionExitZeroAndEveryCommandsUsageErrorsExitOne) {
  TempDir tmp;
  std::string err, out;
  EXPECT_EQ(run_graspflow("--help", &err, &out), 0) << err;
  EXPECT_EQ(run_graspflow("label --help", &err, &out), 0) << err;
  EXPECT_EQ(run_graspflow("--version", &err, &out), 0) << err;
  const std::string x = (tmp / "x").string();
  for (const std::string& args :
       {std::string("objects"), std::string("nonsense"),
        "objects --out " + x + " --seed 18446744073709551616",
        "objects --out " + x + " --seed 007x",
        "render --mesh " + x + " --width 99999999999 --out " + x, std::string("compare")}) {
    EXPECT_EQ(run_graspflow(args, &err), 1) << args;
    EXPECT_FALSE(err.empty()) << args;
  }
  EXPECT_FALSE(fs::exists(tmp / "x"));  // the objects runs wrote nothing
}

// The command line's own errors say what is wrong in its terms: the option, the value and what
// is allowed; the word typed that is not a command or an option, with the commands or a close
// name (tools/graspflow/option_checks.h). Each is a usage error: exit 1 and CLI11's hint line.
TEST(CommandLine, UsageErrorsNameTheWordTheValueAndWhatIsAllowed) {
  TempDir tmp;
  const std::string x = (tmp / "x").string();
  std::ofstream(tmp / "mesh.obj") << "v 0 0 0\n";
  const std::string mesh = (tmp / "mesh.obj").string();
  struct Case {
    std::string args;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases{
      // Values: CLI11 said "Value 0 not in range 0.000000 to 1797693134862315708145274...".
      {"label -n 0 --shards " + x, {"--grasps-per-object: 0 is not a positive integer"}},
      {"label -n 4 --shard-index -2 --shards " + x,
       {"--shard-index: -2 is not a non-negative integer"}},
      {"objects --mesh " + mesh + " --density 0 --out " + x,
       {"--density: 0 is not a positive number"}},
      {"objects --mesh " + mesh + " --friction nan --out " + x,
       {"--friction: nan is not a finite number"}},
      {"evaluate stability --shards " + tmp.path().string() + " --model m --bins 0",
       {"--bins: 0 is not an integer from 1 to 1000"}},
      {"render --mesh " + mesh + " --width 99999999999 --out " + x,
       {"--width: 99999999999 is not an integer from -2147483648 to 2147483647"}},
      {"objects --meshes " + tmp.path().string() + " --table " + (tmp / "none.csv").string() +
           " --out " + x,
       {"--table: " + (tmp / "none.csv").string() + " does not exist"}},
      {"sample --mesh " + tmp.path().string() + " -n 1 --out " + x,
       {"--mesh: " + tmp.path().string() + " is a folder, not a file"}},
      {"label --objects " + mesh + " --shards " + x,
       {"--objects: " + mesh + " is a file, not a folder"}},
      {"sample --sampler vea --mesh " + mesh + " -n 1 --out " + x,
       {"--sampler: 'vea' is not one of antipodal, vae; did you mean 'vae'?"}},
      // Words: CLI11 said "A subcommand is required", naming no word.
      {"lable",
       {"graspflow: 'lable' is not a command (commands: objects, label, config, ",
        "; did you mean 'label'?"}},
      {"perf lable",
       {"graspflow perf: 'lable' is not a command (commands: label, render, sample, stability); "
        "did you mean 'label'?"}},
      {"train stabilty",
       {"graspflow train: 'stabilty' is not a command (commands: stability, vae); did you mean "
        "'stability'?"}},
      {"slurm xyz", {"graspflow slurm: 'xyz' is not a command (commands: label)\n"}},
      {"evaluate", {"graspflow evaluate: give a command (commands: stability, vae)"}},
      {"", {"graspflow: give a command (commands: objects, label, "}},
      {"config", {"graspflow config: give the name (One of: bench, label, "}},
      {"label --grasp-per-object 3",
       {"graspflow label: unknown option '--grasp-per-object'; did you mean "
        "'--grasps-per-object'?"}},
      {"label stray -n 4 --shards " + x,
       {"graspflow label: unexpected argument 'stray' (label takes only options)"}},
      {"config label extra",
       {"graspflow config: unexpected argument 'extra' (config takes one argument, name)"}},
  };
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(run_graspflow(c.args, &err), 1) << c.args;
    for (const std::string& part : c.parts) EXPECT_CONTAINS(err, part) << c.args;
    EXPECT_CONTAINS(err, "Run with --help for more information.") << c.args;
    EXPECT_NOT_CONTAINS(err, "not in range") << c.args;
    EXPECT_NOT_CONTAINS(err, "is required") << c.args;
  }
  // Names the command checks itself, in the same words.
  std::string err;
  EXPECT_EQ(run_graspflow("config lable", &err), 1);
  EXPECT_CONTAINS(err, "graspflow config: error: 'lable' is not a config (configs: bench, label, ");
  EXPECT_CONTAINS(err, "; did you mean 'label'?");
  EXPECT_FALSE(fs::exists(tmp / "x"));
}

// Integers are read as decimal: "010" is ten (CLI11 read it as octal eight, as its check's
// rewrite to decimal was dropped).
TEST(CommandLine, IntegersWithALeadingZeroAreDecimal) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  std::string err, out;
  ASSERT_EQ(run_graspflow(fmt::format("label --objects {} -n 010 --shard-size 010 --shards {} -q",
                                      (tmp / "objects").string(), (tmp / "shards").string()),
                          &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "labeled 20 grasps");
  EXPECT_CONTAINS(out, "2 written, 0 already complete, 2 in the dataset");
}

// A config's checks after loading name a field in the config's terms; the message says where the
// user wrote it: the --config file, or the flag that set the field.
TEST(CommandLine, ConfigCheckErrorsNameTheFileOrTheFlag) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string objects = (tmp / "objects").string();
  std::ofstream(tmp / "my.yaml") << "instances_per_category: 20\nunseen_per_category: 21\n";
  std::ofstream(tmp / "sampler.yaml") << "outer_diameter_m: 0.01\n";
  std::ofstream(tmp / "label.yaml") << "shards:\n  shard_size: 16\n";
  std::ofstream(tmp / "refine.yaml") << "classifiers: [execution, bogus]\n";
  std::ofstream(tmp / "model.yaml") << "stability:\n  point_layers: [64, 0]\n";
  const std::string file = (tmp / "my.yaml").string();
  const std::string grasps = (tmp / "grasps.h5").string();
  std::string err;
  ASSERT_EQ(
      run_graspflow("sample --objects " + objects + " --object box_a -n 4 --out " + grasps, &err),
      0)
      << err;
  struct Case {
    std::string args;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases{
      {"objects --config " + file + " --out " + (tmp / "o").string(),
       {"graspflow objects: error: " + file +
        ": unseen_per_category: 21 exceeds instances_per_category (20)\n"}},
      {"sample --config " + (tmp / "sampler.yaml").string() + " --objects " + objects +
           " --object box_a -n 4 --out " + (tmp / "s.h5").string(),
       {"graspflow sample: error: " + (tmp / "sampler.yaml").string() +
        ": outer_diameter_m: 0.01 m leaves no aperture"}},
      // A field a flag set is the flag's, though a file was given.
      {"label --config " + (tmp / "label.yaml").string() + " --objects " + objects +
           " -n 200000000 --shards " + (tmp / "shards").string(),
       {"graspflow label: error: --grasps-per-object: must be in [1, 100000000], got 200000000"}},
      {"refine --grasps " + file + " --max-evaluations -1 --out " + (tmp / "r.h5").string(),
       {"graspflow refine: error: --max-evaluations: must be >= 0, got -1"}},
      {"refine --grasps " + file + " --method klx --out " + (tmp / "r.h5").string(),
       {"graspflow refine: error: --method: 'klx' is not one of: kl, logd, js, mh, gradient"}},
      // Found when the config is used (the classifiers are built after the grasps are read).
      {"refine --grasps " + grasps + " --config " + (tmp / "refine.yaml").string() +
           " --handover-point 0,0,0 --out " + (tmp / "r.h5").string(),
       {"graspflow refine: error: " + (tmp / "refine.yaml").string() +
        ": classifiers: unknown classifier 'bogus'"}},
      {"refine --grasps " + grasps + " --classifiers handover --out " + (tmp / "r.h5").string(),
       {"graspflow refine: error: --classifiers: the handover classifier needs an object"}},
      {"observe --mesh " + file + " --views 0 --out " + (tmp / "v.h5").string(),
       {"graspflow observe: error: --views: must be in [1, 64], got 0"}},
      // The model's layers (graspflow-learn runs train): file, line and field.
      {"train stability --config " + (tmp / "model.yaml").string() + " --shards " +
           tmp.path().string() + " --out " + (tmp / "m.pt").string(),
       {"graspflow train stability: error: " + (tmp / "model.yaml").string() +
        ":2: stability.point_layers: must be > 0, got 0"}},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(run_graspflow(c.args, &err), 1) << c.args;
    for (const std::string& part : c.parts) EXPECT_CONTAINS(err, part) << c.args;
  }
  EXPECT_FALSE(fs::exists(tmp / "o"));
  EXPECT_FALSE(fs::exists(tmp / "r.h5"));
  EXPECT_FALSE(fs::exists(tmp / "shards"));
}

// `graspflow config label-acronym` prints the preset `label --acronym` uses without --config
// (configs/label-acronym.yaml), and the help says so.
TEST(CommandLine, ConfigLabelAcronymIsThePresetOfLabelAcronym) {
  std::string err, out;
  ASSERT_EQ(run_graspflow("config label-acronym", &err, &out), 0) << err;
  EXPECT_EQ(out, config_to_yaml(sim::acronym_label_config()));
  EXPECT_CONTAINS(out, "replicas: 5");
  EXPECT_EQ(config_to_yaml(load_config<sim::LabelConfig>(fs::path(GRASPFLOW_SOURCE_DIR) /
                                                         "configs/label-acronym.yaml")),
            out);
  ASSERT_EQ(run_graspflow("config label", &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "replicas: 1");
  ASSERT_EQ(run_graspflow("config --help", &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "label-acronym");
  ASSERT_EQ(run_graspflow("label --help", &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "configs/label-acronym.yaml");
}

// The shard's columns, declared once: `graspflow schema shard` lists them in file order, as a
// shard written by the labeler holds them, and the table in docs/output-formats.md is that listing.
TEST(CommandLine, SchemaShardIsTheShardsLayoutAndTheDocumentedTable) {
  std::string err, markdown, json_text;
  ASSERT_EQ(run_graspflow("schema shard", &err, &markdown), 0) << err;
  ASSERT_EQ(run_graspflow("schema shard --format json", &err, &json_text), 0) << err;
  const auto listing = nlohmann::json::parse(json_text);
  EXPECT_EQ(listing["schema"], dataset::kShardSchema.name);
  ASSERT_EQ(listing["columns"].size(), dataset::shard_columns().size());
  std::vector<std::string> names;
  for (const auto& column : listing["columns"]) {
    names.push_back(column["name"]);
    EXPECT_CONTAINS(markdown, "| `" + names.back() + "` | " + column["dtype"].get<std::string>());
  }
  EXPECT_CONTAINS(read_bytes(fs::path(GRASPFLOW_SOURCE_DIR) / "docs/output-formats.md"), markdown);

  TempDir tmp;
  const std::vector<objects::ObjectModel> set = {
      objects::make_box_object("box_a", {0.05, 0.05, 0.05})};
  sim::LabelConfig config;
  config.grasps_per_object = 4;
  sim::Labeler labeler(set, config);
  dataset::write_shard(tmp / "shard.h5", labeler.label_range(0, 4), set, {}, 0);
  const h5::File file = h5::File::open_read(tmp / "shard.h5");
  std::vector<std::string> written;  // the per-grasp datasets: 4 rows
  for (const std::string& path : h5::dataset_paths(file.root()))
    if (!path.starts_with("objects/")) written.push_back(path);
  std::vector<std::string> sorted_names = names;
  std::sort(sorted_names.begin(), sorted_names.end());
  EXPECT_EQ(written, sorted_names);
  EXPECT_EQ(run_graspflow("schema observation", &err), 1);
  EXPECT_CONTAINS(err, "graspflow schema: error: 'observation' is not a format (formats: shard)");
}

// The speed measurements are `perf`; `benchmark`, their old name, still runs them for this
// release, saying so on stderr, and `bench` (the quality benchmark) is another command.
TEST(CommandLine, PerfIsTheSpeedCommandAndBenchmarkStillRunsItWithANotice) {
  TempDir tmp;
  write_small_set(tmp / "objs");
  const std::string notice =
      "graspflow: 'benchmark' is now 'perf' (the old name goes in the next release)\n";
  std::string err, out;
  ASSERT_EQ(run_graspflow("perf --help", &err, &out), 0) << err;
  for (const char* sub : {"label", "render", "sample", "stability"}) EXPECT_CONTAINS(out, sub);
  EXPECT_NOT_CONTAINS(err, notice);
  ASSERT_EQ(run_graspflow("perf sample --help", &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "--grasps");

  const std::string sample =
      " sample --objects " + (tmp / "objs").string() + " --object box_a --grasps 10 -j 1";
  ASSERT_EQ(run_graspflow("perf" + sample, &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "antipodal sampling: ");
  EXPECT_NOT_CONTAINS(err, notice);
  ASSERT_EQ(run_graspflow("benchmark" + sample, &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "object box_a, 1 thread(s)");
  EXPECT_CONTAINS(out, "antipodal sampling: ");
  EXPECT_EQ(err, notice);  // one line, and nothing else
  // The old name takes the same options and reports errors as perf does.
  EXPECT_EQ(run_graspflow("benchmark sample --objects " + (tmp / "objs").string() +
                              " --object nope --grasps 10",
                          &err),
            1);
  EXPECT_EQ(err.rfind(notice, 0), 0u) << err;
  EXPECT_CONTAINS(err, "graspflow perf sample: error: --object: no object named 'nope'");
}

// An absurd plan (here 2 x 10^8 shards of one grasp) is refused before any work, not probed shard
// by shard (which took hours).
TEST(LabelCommand, AnAbsurdShardPlanIsRefusedUpFront) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string cmd = fmt::format(
      "timeout 60 {} label --objects {} -n 100000000 --shard-size 1 --shards {} -q >{} 2>{}",
      GRASPFLOW_BIN, (tmp / "objects").string(), (tmp / "shards").string(), (tmp / "out").string(),
      (tmp / "err").string());
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1) << "124 = still probing after 60 s";
  const std::string err = read_bytes(tmp / "err");
  EXPECT_CONTAINS(err, "would be 200000000 shards, more than 100000");
  EXPECT_FALSE(has_shards(tmp / "shards"));
  // The same plan as a Slurm job array.
  const std::string slurm = fmt::format(
      "timeout 60 {} slurm label --objects {} -n 100000000 --shard-size 1 --tasks 2 --shards {} "
      "--dry-run >{} 2>{}",
      GRASPFLOW_BIN, (tmp / "objects").string(), (tmp / "shards").string(), (tmp / "out").string(),
      (tmp / "err").string());
  const int slurm_status = std::system(slurm.c_str());
  ASSERT_TRUE(WIFEXITED(slurm_status));
  EXPECT_EQ(WEXITSTATUS(slurm_status), 1);
  EXPECT_CONTAINS(read_bytes(tmp / "err"), "would be 200000000 shards");
  EXPECT_FALSE(fs::exists(tmp / "shards" / "slurm"));
}

// The rows of `object` in a shard, in grasp_index order (as compare and label --poses take them).
std::vector<Pose> shard_poses_of(const fs::path& shard, const std::string& object) {
  const ShardContents contents = read_shard(shard);
  std::vector<GraspRecord> rows;
  for (const GraspRecord& r : contents.records)
    if (contents.object_names[static_cast<std::size_t>(r.object_index)] == object)
      rows.push_back(r);
  std::stable_sort(rows.begin(), rows.end(), [](const GraspRecord& a, const GraspRecord& b) {
    return a.grasp_index < b.grasp_index;
  });
  std::vector<Pose> out;
  for (const GraspRecord& r : rows) out.push_back(r.X_OG);
  return out;
}

TEST(LabelPoses, AShardOfSeveralObjectsNeedsObjectAndGivesOnlyThatObjectsRows) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string objects = (tmp / "objects").string();
  std::string err, out;
  // 24 grasps per object in shards of 16: shard 1 holds box_a's last 8 and can_a's first 8.
  ASSERT_EQ(run_graspflow(fmt::format("label --objects {} -n 24 --shard-size 16 --shards {} -q",
                                      objects, (tmp / "shards").string()),
                          &err),
            0)
      << err;
  const fs::path mixed = tmp / "shards" / "shard-00001.h5";
  ASSERT_EQ(shard_poses_of(mixed, "can_a").size(), 8u);
  // Without --object: refused, naming the objects it holds (it used to label all 16 rows on one
  // object, half of them in the wrong frame).
  EXPECT_EQ(run_graspflow(fmt::format("label --objects {} --poses {} --out {} -q", objects,
                                      mixed.string(), (tmp / "all.h5").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "holds grasps of 2 objects (box_a, can_a): choose one with --object NAME");
  EXPECT_FALSE(fs::exists(tmp / "all.h5"));
  // With --object: that object's rows only, in grasp_index order.
  ASSERT_EQ(run_graspflow(fmt::format("label --objects {} --object can_a --poses {} --out {} -q",
                                      objects, mixed.string(), (tmp / "can.h5").string()),
                          &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "labeled 8 given poses on can_a");
  const std::vector<Pose> expected = shard_poses_of(mixed, "can_a");
  const std::vector<Pose> labeled = objects::read_grasp_poses(tmp / "can.h5");
  ASSERT_EQ(labeled.size(), expected.size());
  for (std::size_t i = 0; i < labeled.size(); ++i)
    EXPECT_TRUE(labeled[i].matrix() == expected[i].matrix()) << "row " << i;
  // An object the file holds no grasps of: refused, naming what it holds.
  EXPECT_EQ(run_graspflow(fmt::format("label --objects {} --object can_a --poses {} --out {} -q",
                                      objects, (tmp / "shards" / "shard-00000.h5").string(),
                                      (tmp / "wrong.h5").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "no grasps of object 'can_a' (objects/name with grasps: box_a)");
  // A set of one other object, no --object: the same refusal (the poses are box_a's).
  objects::ObjectModel other = objects::make_box_object("box_b", Vec3(0.05, 0.04, 0.06));
  objects::write_object_set({other}, tmp / "other");
  EXPECT_EQ(
      run_graspflow(
          fmt::format("label --objects {} --poses {} --out {} -q", (tmp / "other").string(),
                      (tmp / "shards" / "shard-00000.h5").string(), (tmp / "wrong.h5").string()),
          &err),
      1);
  EXPECT_CONTAINS(err, "no grasps of object 'box_b'");
  EXPECT_FALSE(fs::exists(tmp / "wrong.h5"));
}

// Issue 14, item 1: a second run into a folder in use is refused naming the first run's host
// and pid; a kill -9 of the first releases its lock (the kernel drops it).
TEST(LabelCommand, SecondRunIntoAFolderInUseIsRefusedAndAKillReleasesTheLock) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const fs::path shards = tmp / "shards";
  const std::string long_run =
      fmt::format("label --objects {} -n 100000 --shard-size 50 --threads 1 -q --shards {}",
                  (tmp / "objects").string(), shards.string());
  const std::string start = fmt::format("{} {} >/dev/null 2>&1 & echo $!", GRASPFLOW_BIN, long_run);
  FILE* pipe = ::popen(start.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  int pid = 0;
  ASSERT_EQ(std::fscanf(pipe, "%d", &pid), 1);
  ::pclose(pipe);
  const std::string pid_line = fmt::format("pid={}", pid);
  for (int i = 0;
       i < 600 && read_bytes(shards / "dataset.lock").find(pid_line) == std::string::npos; ++i)
    ::usleep(50'000);
  ASSERT_CONTAINS(read_bytes(shards / "dataset.lock"), pid_line)
      << "the first run did not take the lock";
  char host[256] = {};
  ::gethostname(host, sizeof(host) - 1);

  for (const std::string& args : {long_run,
                                  fmt::format("label --objects {} -n 24 --seed 9 -q --shards {}",
                                              (tmp / "objects").string(), shards.string()),
                                  fmt::format("verify --shards {} --repair", shards.string())}) {
    std::string err;
    EXPECT_EQ(run_graspflow(args, &err), 1) << args;
    EXPECT_CONTAINS(err, "is in use by graspflow label") << args;
    EXPECT_CONTAINS(err, fmt::format("pid {} on host {}", pid, host));
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line: " << err;
  }

  ::kill(pid, SIGKILL);
  std::string err;
  int status = 1;
  for (int i = 0; i < 200 && status != 0; ++i) {
    ::usleep(50'000);
    status = run_graspflow(
        fmt::format("verify --shards {} --repair --allow-missing -q", shards.string()), &err);
  }
  EXPECT_EQ(status, 0) << "the lock outlived its run: " << err;
  for (const auto& e : fs::directory_iterator(shards))
    EXPECT_NOT_CONTAINS(e.path().filename().string(), ".tmp.");
}
// Issue 14, item 2 at the command line: a shard of another dataset is never overwritten or
// removed; verify --repair keeps it and exits 1, label refuses to run.
TEST(LabelCommand, ShardOfAnotherDatasetIsKeptAndRefused) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string objects = (tmp / "objects").string();
  auto label = [&](const std::string& dir, int seed, std::string* err) {
    return run_graspflow(fmt::format("label --objects {} -n 8 --shard-size 4 --seed {} -q "
                                     "--threads 1 --shards {}",
                                     objects, seed, (tmp / dir).string()),
                         err);
  };
  std::string err;
  ASSERT_EQ(label("a", 1, &err), 0) << err;
  ASSERT_EQ(label("b", 2, &err), 0) << err;
  fs::copy_file(tmp / "b" / "shard-00001.h5", tmp / "a" / "shard-00001.h5",
                fs::copy_options::overwrite_existing);
  const std::string foreign = read_bytes(tmp / "a" / "shard-00001.h5");
  EXPECT_EQ(
      run_graspflow(
          fmt::format("verify --shards {} --repair --allow-missing", (tmp / "a").string()), &err),
      1);
  EXPECT_CONTAINS(err, "kept");
  EXPECT_CONTAINS(err, "belongs to another dataset: made with a different config");
  EXPECT_EQ(label("a", 1, &err), 1);
  EXPECT_CONTAINS(err, "shard-00001.h5: belongs to another dataset");
  EXPECT_CONTAINS(err, "refusing to overwrite it");
  EXPECT_EQ(read_bytes(tmp / "a" / "shard-00001.h5"), foreign);
  // Without dataset.json, a run of another config is refused too, and changes nothing.
  fs::remove(tmp / "b" / "dataset.json");
  EXPECT_EQ(label("b", 3, &err), 1);
  EXPECT_CONTAINS(err, "has no dataset.json and holds shards of another dataset");
  EXPECT_FALSE(fs::exists(tmp / "b" / "dataset.json"));
  EXPECT_EQ(label("b", 2, &err), 0) << err;  // its own config rewrites it
  EXPECT_TRUE(fs::exists(tmp / "b" / "dataset.json"));
}
}  // namespace
}  // namespace graspflow::sim
