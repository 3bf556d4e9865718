// The CI smoke benchmark end to end (configs/smoke.yaml): a small object set labeled, small
// models trained, `graspflow bench` run; the report files parse, the compute is matched, and
// the thresholds and the output-folder rules hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "graspflow/bench/benchmark.h"
#include "graspflow/core/error.h"
#include "test_support.h"

namespace graspflow::testing {
namespace {

TEST(BenchConfigFiles, ShippedConfigEqualsTheDefaultsAndTheOthersLoad) {
  const fs::path configs = fs::path(GRASPFLOW_SOURCE_DIR) / "configs";
  EXPECT_EQ(config_to_yaml(load_config<bench::BenchConfig>(configs / "bench.yaml")),
            config_to_yaml(bench::BenchConfig{}));
  for (const char* name : {"smoke.yaml", "paper.yaml", "quick-bench.yaml"})
    EXPECT_NO_THROW(bench::check_bench_config(load_config<bench::BenchConfig>(configs / name)))
        << name;
  bench::BenchConfig no_flow;
  no_flow.methods = {"mh"};
  // MH needs the flow's budget.
  EXPECT_THROW_MESSAGE(bench::check_bench_config(no_flow), "methods", "[mh]", "must include kl");
  // A method refine does not know is named by the benchmark's field (refine's is "method").
  bench::BenchConfig unknown;
  unknown.methods = {"kl", "langevin"};
  EXPECT_THROW_MESSAGE(bench::check_bench_config(unknown), "methods: unknown method 'langevin'");
  // The sampler's fields are named by their section in the benchmark's config.
  bench::BenchConfig narrow;
  narrow.antipodal.finger_width_m = 0.07;
  EXPECT_THROW_MESSAGE(bench::check_bench_config(narrow), "antipodal.outer_diameter_m",
                       "no aperture", "antipodal.finger_width_m 0.07");
}

TEST(BenchConfigFiles, BadCoverageValuesNameTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"coverage:\n  radius_m: 0\n", "radius_m"},
      {"coverage:\n  angle_deg: 0\n", "angle_deg"},
      {"coverage:\n  angle_deg: 181\n", "angle_deg"},
      {"coverage:\n  reference_candidates: 0\n", "reference_candidates"},
      {"coverage:\n  candidates:\n    rolls: 0\n", "rolls"},
      {"coverage:\n  radius: 0.02\n", "radius"}};
  for (const auto& [text, key] : cases) {
    bench::BenchConfig config;
    SCOPED_TRACE(text);
    EXPECT_THROW_MESSAGE(load_config_text(text, "bad.yaml", config), "bad.yaml", key);
  }
}

class SmokeBench : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    std::ofstream(*dir_ / "objects.yaml")
        << "seed: 0\ninstances_per_category: 4\nunseen_per_category: 1\ndensity_kg_m3: 150\n"
           "friction: 1\ncategories: [box, cylinder]\n";
    // 8 stability epochs: at 4, LibTorch's CPU-dependent rounding decided the gate (KL kept
    // 0.892 of the antipodal successes on one machine, >= 0.9 on another); at 8 it keeps 0.975.
    std::ofstream(*dir_ / "train.yaml")
        << "clouds:\n  clouds: 1\nstability:\n  epochs: 8\nvae:\n  epochs: 15\n";
    const std::string d = dir_->path().string();
    for (const std::string& args :
         {fmt::format("objects --config {0}/objects.yaml --out {0}/objs", d),
          fmt::format("label --objects {0}/objs --grasps-per-object 200 --shards {0}/shards -q", d),
          fmt::format("train stability --objects {0}/objs --shards {0}/shards --config "
                      "{0}/train.yaml --out {0}/stability.pt -q",
                      d),
          fmt::format("train vae --objects {0}/objs --shards {0}/shards --config {0}/train.yaml "
                      "--out {0}/vae.pt -q",
                      d)}) {
      std::string err;
      ASSERT_EQ(run_graspflow(args, &err), 0) << args << "\n" << err;
    }
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string bench_args(const std::string& out, const std::string& extra = "") {
    const std::string d = dir_->path().string();
    return fmt::format(
        "bench --objects {0}/objs --config {1}/configs/smoke.yaml --stability-model "
        "{0}/stability.pt --vae-model {0}/vae.pt --out {0}/{2} -q {3}",
        d, GRASPFLOW_SOURCE_DIR, out, extra);
  }
  static TempDir* dir_;
};
TempDir* SmokeBench::dir_ = nullptr;

TEST_F(SmokeBench, RunsWritesAParsableReportAndMatchesCompute) {
  std::string err, out;
  ASSERT_EQ(run_graspflow(bench_args("report"), &err, &out), 0) << err << out;
  const fs::path report = *dir_ / "report";
  for (const char* f : {"results.json", "results.csv", "report.md", "boxplots.png", "coverage.png",
                        "snapshot_before.png", "snapshot_after.png", "config.yaml"})
    EXPECT_TRUE(fs::exists(report / f)) << f;
  const auto json = nlohmann::json::parse(read_bytes(report / "results.json"));
  EXPECT_EQ(json["schema"], "graspflow.bench");
  ASSERT_TRUE(json["rows"].is_array());
  std::size_t mh_rows = 0;
  for (const auto& c : json["compute_checks"]) {
    if (c["method"] != "mh") continue;
    ++mh_rows;
    EXPECT_GE(c["cost_ratio"].get<double>(), 0.9) << c.dump();
    EXPECT_LE(c["cost_ratio"].get<double>(), 1.1) << c.dump();
  }
  EXPECT_GT(mh_rows, 0u);
  for (const auto& r : json["rows"]) {
    EXPECT_LE(r["stable_after"].get<std::int64_t>(), r["grasps"].get<std::int64_t>());
    EXPECT_LE(r["success_before"].get<std::int64_t>(), r["stable_before"].get<std::int64_t>());
  }
  // Coverage: in [0, 1], defined exactly when the object has a reference grasp; distinct
  // successes at most the successes; the object's held reference the same in all its rows.
  std::map<std::string, std::int64_t> held;
  for (const auto& r : json["rows"]) {
    const auto reference = r["reference_successes"].get<std::int64_t>();
    const auto reference_held = r["reference_held"].get<std::int64_t>();
    EXPECT_LE(reference, reference_held) << r.dump();
    EXPECT_LE(reference_held, 240) << "configs/smoke.yaml's reference_candidates";
    const auto [it, added] = held.emplace(r["object"].get<std::string>(), reference_held);
    EXPECT_EQ(it->second, reference_held) << r.dump();
    std::vector<const char*> phases{"before"};
    if (!r["skipped"].get<bool>()) phases.push_back("after");
    for (const std::string phase : phases) {
      const auto& c = r["coverage_" + phase];
      EXPECT_EQ(c.is_null(), reference == 0) << phase << " " << r.dump();
      if (!c.is_null()) {
        EXPECT_GE(c.get<double>(), 0.0) << r.dump();
        EXPECT_LE(c.get<double>(), 1.0) << r.dump();
      }
      const auto distinct = r["distinct_" + phase].get<std::int64_t>();
      EXPECT_GE(distinct, 0);
      EXPECT_LE(distinct, r["success_" + phase].get<std::int64_t>()) << r.dump();
      EXPECT_EQ(distinct == 0, r["success_" + phase].get<std::int64_t>() == 0) << r.dump();
    }
  }
  EXPECT_TRUE(std::any_of(held.begin(), held.end(), [](const auto& h) { return h.second > 0; }))
      << "no object has a held reference grasp";
  EXPECT_EQ(json["schema_version"], 2);
  const std::string csv = read_bytes(report / "results.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')).find("object,category,sampler,method,classifiers"), 0u)
      << csv.substr(0, 200);
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')),
            json["rows"].size() + 1);
  const std::string png = read_bytes(report / "boxplots.png");
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(std::system(fmt::format("/usr/bin/python3 -c \"import matplotlib.image as m; "
                                    "assert m.imread('{}').shape[0] > 100\"",
                                    (report / "snapshot_after.png").string())
                            .c_str()),
            0);
  const std::string md = read_bytes(report / "report.md");
  EXPECT_CONTAINS(md, "| vae | S | kl |");
  EXPECT_CONTAINS(md, "## Coverage");
  EXPECT_CONTAINS(md, "| vae | S | before |");
  EXPECT_CONTAINS(md, "![coverage](coverage.png)");
  EXPECT_EQ(read_bytes(report / "coverage.png").substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));

  // The same folder again is refused without --force; nothing else is left behind.
  EXPECT_EQ(run_graspflow(bench_args("report"), &err), 1);
  EXPECT_CONTAINS(err, "--force");
}

TEST_F(SmokeBench, MissedThresholdFailsAfterWritingTheReport) {
  std::ofstream(*dir_ / "strict.yaml") << "grasps_per_object: 20\nsamplers: [antipodal]\n"
                                          "methods: [kl, mh]\nclassifier_sets: [S]\n"
                                          "snapshots:\n  enabled: false\n"
                                          "thresholds:\n  min_kl_median_improvement: 1000\n";
  const std::string d = dir_->path().string();
  std::string err;
  EXPECT_EQ(run_graspflow(fmt::format("bench --objects {0}/objs --config {0}/strict.yaml "
                                      "--stability-model {0}/stability.pt --out {0}/strict -q",
                                      d),
                          &err),
            1);
  EXPECT_CONTAINS(err, "threshold missed");
  EXPECT_TRUE(fs::exists(*dir_ / "strict" / "report.md"));
}

TEST_F(SmokeBench, BadInputLeavesNoReport) {
  std::string err;
  const std::string d = dir_->path().string();
  // A stability model that is a VAE.
  EXPECT_EQ(run_graspflow(fmt::format("bench --objects {0}/objs --config {1}/configs/smoke.yaml "
                                      "--stability-model {0}/vae.pt --vae-model {0}/vae.pt "
                                      "--out {0}/bad -q",
                                      d, GRASPFLOW_SOURCE_DIR),
                          &err),
            1);
  EXPECT_CONTAINS(err, "expected 'graspflow.stability'");
  std::ofstream(*dir_ / "typo.yaml") << "grasps_per_objekt: 3\n";
  EXPECT_EQ(run_graspflow(fmt::format("bench --objects {0}/objs --config {0}/typo.yaml --out "
                                      "{0}/bad -q",
                                      d),
                          &err),
            1);
  EXPECT_CONTAINS(err, "grasps_per_objekt");
  EXPECT_FALSE(fs::exists(*dir_ / "bad"));
  for (const auto& e : fs::directory_iterator(dir_->path()))
    EXPECT_NOT_CONTAINS(e.path().filename().string(), ".bad.partial");
}

}  // namespace
}  // namespace graspflow::testing
