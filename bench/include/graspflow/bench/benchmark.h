// The refinement benchmark (GraspFlow's simulation experiment, reference section 7), judged by
// our own shake test:
//
//   for each object (the unseen split of the built-in set by default):
//     cloud  = the robot's observation (learn::observe_cloud, cloud 0 of `clouds`)
//     for each sampler (vae, antipodal): N grasps, judged (before)
//       for each classifier set (S; S+E; S+E+H where the object has a handle part):
//         for each method: refine, judge (after)
//
// Success: S = stable in the shake test; S+E = stable and executable (an IK solution with
// manipulability >= execution.w_th from the configured base); S+E+H = also outside the
// handover radius of the handle. Relative improvement = successes after / successes before
// (report.h, ZeroBefore: how an object with no success before counts).
//
// Matched compute: the flow (kl) runs first. Its cost is counted in value-evaluation units,
// cost = value evaluations + r x gradient evaluations, with r the measured time of a value-and-
// gradient evaluation over a value-only one (measured per object and classifier set). MH, which
// only evaluates values, gets the flow's cost as its evaluation budget (mh_match: cost, the
// default, deterministic) or the flow's wall time (mh_match: time). The gradient baseline runs
// gradient_iterations (by default the flow's, hence the same cost).
//
// Coverage (coverage.h; coverage: section): for each object, a reference set of
// reference_candidates candidates from the labeler's candidate sampler (sim/candidates.h, the
// one `graspflow label` uses, with the coverage.candidates settings), seeded by the bench seed's
// own stream and the object's index in the run, judged by the same judge. For each row the
// reference is the candidates that meet the row's criterion (held; held and executable; also
// outside the handover radius), so that every classifier set can reach 1. coverage_before /
// _after = share of the reference within radius_m and angle_deg of a successful grasp of the
// samples / of the refined grasps; distinct_before / _after = distinct successful grasps.
//
// Every default is in configs/bench.yaml (a test checks it); configs/smoke.yaml is the CI smoke
// benchmark and configs/paper.yaml the paper's scale.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "graspflow/bench/antipodal_sampler.h"
#include "graspflow/bench/report.h"
#include "graspflow/core/config.h"
#include "graspflow/learn/train.h"
#include "graspflow/objects/object.h"
#include "graspflow/refine/config.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/world.h"

namespace graspflow::bench {

struct BenchObjects {
  std::string split = "unseen";  // unseen | train | all
  int per_category = 0;          // at most this many per category (0: all)

  template <class V>
  void visit(V& v) {
    v.choice("split", split, {"unseen", "train", "all"});
    v("per_category", per_category, in_range(0, 1000000));
  }
};

struct BenchModels {
  std::string stability = "out/models/stability.pt";  // relative to the working folder
  std::string vae = "out/models/vae.pt";

  template <class V>
  void visit(V& v) {
    v("stability", stability);
    v("vae", vae);
  }
};

struct BenchJudge {
  sim::WorldConfig world;
  sim::ShakeConfig shake;

  template <class V>
  void visit(V& v) {
    v.section("world", world);
    v.section("shake", shake);
  }
};

struct BenchThresholds {
  // Fails the run (exit 1, after writing the report) when the median relative improvement of kl
  // with classifier set S is below this for any sampler (0: not checked) ...
  double min_kl_median_improvement = 0.0;
  // ... or when a method used more than (1 + this) times the flow's cost (< 0: not checked).
  double max_budget_excess = 0.1;

  template <class V>
  void visit(V& v) {
    v("min_kl_median_improvement", min_kl_median_improvement, non_negative());
    v("max_budget_excess", max_budget_excess);
  }
};

struct BenchSnapshots {
  bool enabled = true;  // the first object's grasps before and after kl (classifier set S)
  int grasps = 12;
  int width = 480, height = 360;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("grasps", grasps, in_range(1, 1000));
    v("width", width, in_range(16, 8192));
    v("height", height, in_range(16, 8192));
  }
};

struct BenchCoverage {
  bool enabled = true;
  int reference_candidates = 2000;  // per object (ACRONYM's count)
  double radius_m = 0.02;           // same grasp: pad centres at most this far apart ...
  double angle_deg = 30;            // ... and rotated at most this much (coverage.h)
  sim::CandidateConfig candidates;  // the reference's candidate sampler (configs/label.yaml's)

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("reference_candidates", reference_candidates, in_range(1, 10000000));
    v("radius_m", radius_m, positive());
    v("angle_deg", angle_deg, Bounds{0.0, 180.0, true, false});
    v.section("candidates", candidates);
  }
};

struct BenchConfig {
  std::uint64_t seed = 1;
  int grasps_per_object = 200;  // the paper: 5000 (configs/paper.yaml)
  BenchObjects objects;
  std::vector<std::string> samplers{"vae", "antipodal"};
  std::vector<std::string> methods{"kl", "logd", "mh", "gradient"};
  std::vector<std::string> classifier_sets{"S", "S+E", "S+E+H"};
  int flow_iterations = 50;
  int gradient_iterations = 50;
  std::string mh_match = "cost";
  // r, the cost of a value-and-gradient evaluation in value evaluations; 0: measured per object
  // and classifier set (then MH's iteration count depends on the machine's timing; give r to
  // make the whole run deterministic).
  double gradient_cost = 0.0;
  std::string zero_before = "exclude";
  BenchModels models;
  refine::FlowConfig flow;
  refine::MhConfig mh;
  refine::GradientConfig gradient;
  refine::ExecutionConfig execution;
  refine::HandoverConfig handover;
  AntipodalConfig antipodal;
  learn::CloudConfig clouds;
  BenchJudge judge;
  BenchThresholds thresholds;
  BenchSnapshots snapshots;
  BenchCoverage coverage;

  template <class V>
  void visit(V& v) {
    v("seed", seed);
    v("grasps_per_object", grasps_per_object, in_range(1, 10000000));
    v.section("objects", objects);
    v("samplers", samplers);
    v("methods", methods);
    v("classifier_sets", classifier_sets);
    v("flow_iterations", flow_iterations, in_range(1, 100000));
    v("gradient_iterations", gradient_iterations, in_range(1, 100000));
    v.choice("mh_match", mh_match, {"cost", "time"});
    v("gradient_cost", gradient_cost, non_negative());
    v.choice("zero_before", zero_before, {"exclude", "add_one"});
    v.section("models", models);
    v.section("flow", flow);
    v.section("mh", mh);
    v.section("gradient", gradient);
    v.section("execution", execution);
    v.section("handover", handover);
    v.section("antipodal", antipodal);
    v.section("clouds", clouds);
    v.section("judge", judge);
    v.section("thresholds", thresholds);
    v.section("snapshots", snapshots);
    v.section("coverage", coverage);
  }
};

// Fails naming the field on an unknown sampler, method or classifier set, or a method list
// without kl (the reference every other method's compute is matched to).
void check_bench_config(const BenchConfig& config);

struct BenchOptions {
  std::filesystem::path out;  // the report folder: must not exist unless `force`
  bool force = false;
  int threads = 2;
  bool progress = true;
  std::string config_file;  // for the report
};

struct BenchOutcome {
  BenchReport report;
  std::vector<std::string> threshold_failures;  // empty: passed
  double wall_s = 0;
};

// Runs the benchmark on `objects` (already filtered by the caller or not: config.objects is
// applied here) and writes the report folder atomically (a temporary folder renamed at the
// end; with `force` an existing folder is replaced only then).
BenchOutcome run_benchmark(const std::vector<objects::ObjectModel>& objects,
                           const BenchConfig& config, const BenchOptions& options);

}  // namespace graspflow::bench
