// Reports of the refinement benchmark: per-object rows in, summaries, paired method comparisons,
// compute checks and the files (results.json, results.csv, report.md, boxplots.png) out.
// Pure data: no LibTorch, no simulator.
//
// Coverage (coverage.h) beside success: per row, the share of the object's reference grasps
// (shake-tested candidates of the labeler's sampler that meet the row's success criterion) that
// a successful grasp reaches, before and after refinement, and the number of distinct successful
// grasps. An object without a reference grasp has no coverage: it is left out of the coverage
// medians and named.
//
// Relative improvement of an object (the paper's measure) = successful grasps after refinement /
// successful grasps before, on the same grasps. An object with no success before has no ratio;
// ZeroBefore says what to do with it:
//   exclude  the object has no relative improvement: it is left out of the medians and the tests
//            of its group, and counted and named in the report;
//   add_one  (after + 1) / (before + 1) for that object only (other objects keep after / before).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "graspflow/bench/stats.h"

namespace graspflow::bench {

enum class ZeroBefore { kExclude, kAddOne };

// after / before, with `policy` when before == 0. Fails on negative counts.
std::optional<double> relative_improvement(std::int64_t success_before, std::int64_t success_after,
                                           ZeroBefore policy);

// One object refined by one method from one sampler's grasps under one classifier set.
struct BenchRow {
  std::string object, category, sampler, method, classifiers;
  std::int64_t grasps = 0, stable_before = 0, stable_after = 0, success_before = 0,
               success_after = 0;
  std::int64_t executable_after = -1;         // -1: not computed
  std::int64_t stable_executable_after = -1;  // stable and executable; -1: not computed
  std::optional<double> relative_improvement;
  std::int64_t value_evaluations = 0, gradient_evaluations = 0;
  double cost_units = 0;         // evaluations weighted by their measured cost
  double budget_cost_units = 0;  // the budget the method was given, 0 = none
  double wall_s = 0, budget_wall_s = 0;
  std::string note;  // e.g. "skipped: no handle part"
  bool skipped = false;
  // Coverage; -1 and empty: not computed (coverage disabled; after: skipped rows).
  std::int64_t reference_held = -1;       // the object's reference candidates held (shake test)
  std::int64_t reference_successes = -1;  // of those, meeting this row's criterion: the reference
  std::optional<double> coverage_before, coverage_after;  // also empty with no reference grasp
  std::int64_t distinct_before = -1, distinct_after = -1;
};

// Sets relative_improvement of every row that is not skipped from its success counts.
void fill_relative_improvements(std::vector<BenchRow>& rows, ZeroBefore policy);

// A requested comparison; an empty `other` means every other method present.
struct MethodPair {
  std::string reference, other;
};
// "kl" against every other method, and "logd" against "mh".
std::vector<MethodPair> default_method_pairs();

struct BenchReport {
  std::string title;
  std::string config_yaml;
  std::uint64_t seed = 0;
  std::vector<std::pair<std::string, std::string>> settings;  // shown at the top of the Markdown
  std::vector<BenchRow> rows;
  std::vector<std::string> images;                                // relative paths of PNGs to embed
  std::vector<MethodPair> method_pairs = default_method_pairs();  // the comparisons reported
};

// One (sampler, classifiers, method) across objects. Rows that are skipped are ignored; rows
// without a relative improvement are "excluded" (named, not in the summary). The pooled success
// rates (sum of successes / sum of grasps) cover every row that is not skipped, excluded ones
// too: they need no ratio, and leaving out objects with no success before would inflate them.
struct GroupSummary {
  std::string sampler, classifiers, method;
  Summary relative_improvement;  // over the objects used
  std::size_t objects_used = 0, objects_excluded = 0, objects_skipped = 0;
  std::vector<std::string> excluded_objects;
  std::int64_t grasps = 0, success_before = 0, success_after = 0;
  double success_rate_before = 0, success_rate_after = 0;  // NaN when grasps = 0
  // Coverage across the objects that have one; objects run without a reference grasp are named.
  // Distinct successes are summed over the objects run, as the successes are (-1: not computed).
  Summary coverage_before, coverage_after;
  std::vector<std::string> objects_without_reference;
  std::int64_t distinct_before = -1, distinct_after = -1;
};

// Groups in order of first appearance. Fails on two rows for the same object in one group.
std::vector<GroupSummary> summarize_groups(const std::vector<BenchRow>& rows);

// The reference method against another, within one sampler and classifier set, over the objects
// where both have a relative improvement. x = reference, y = other in both tests.
struct Comparison {
  std::string sampler, classifiers, reference, other;
  std::vector<std::string> objects;  // the paired objects
  PairedTest wilcoxon, t_test;
  std::size_t comparisons = 0;  // m: the number of comparisons in the report
  double wilcoxon_p_bonferroni = 0, t_p_bonferroni = 0;
  double win_rate = 0;  // fraction of paired objects where the reference is strictly better; NaN
                        // when none are paired
};

// Every pair whose two methods both appear for a sampler and classifier set (each unordered pair
// once), in order of first appearance. Bonferroni's m is the number of comparisons returned.
std::vector<Comparison> compare_methods(
    const std::vector<BenchRow>& rows,
    const std::vector<MethodPair>& pairs = default_method_pairs());

// A method's compute against the reference (flow) method on the same object, sampler and
// classifier set. Ratios are NaN when the reference's value is not positive.
struct ComputeCheck {
  std::string object, sampler, classifiers, method, reference;
  double cost_units = 0, reference_cost_units = 0, cost_ratio = 0;
  double wall_s = 0, reference_wall_s = 0, wall_ratio = 0;
  double budget_use = 0;  // cost_units / budget_cost_units, NaN without a budget
};
// Every row that is not skipped and not the reference, whose object has a reference row.
std::vector<ComputeCheck> compute_checks(const std::vector<BenchRow>& rows,
                                         const std::string& reference = "kl");

inline constexpr const char* kBenchSchema = "graspflow.bench";
inline constexpr int kBenchSchemaVersion = 2;  // 2: coverage fields (rows, summary)

// The writers compute the summary, the comparisons (of report.method_pairs) and the compute
// checks (against "kl") from report.rows.
// results.json: schema, schema_version, title, config, seed, settings ([key, value] pairs),
// versions {graspflow, project_revision, hdf5}, rows, summary, comparisons, compute_checks,
// images. Field names are those of the structs above; NaN and absent values are null.
void write_results_json(const std::filesystem::path& path, const BenchReport& report);
// results.csv: a header naming BenchRow's fields in order, one line per row; absent values
// (relative_improvement, executable_after = -1, coverage not computed) are empty; fields with a
// comma, quote or line break are quoted (RFC 4180).
void write_results_csv(const std::filesystem::path& path, const std::vector<BenchRow>& rows);
// report.md: title, settings, summary, coverage (when computed: success rate, median coverage and
// distinct successes before and per method, the reference grasps per object), comparisons,
// compute, excluded and skipped objects, images.
void write_markdown_report(const std::filesystem::path& path, const BenchReport& report);

// Runs tools/bench_plots.py with /usr/bin/python3 on `results_json`, writing
// out_dir/boxplots.png (created if needed), and out_dir/coverage.png (success rate against median
// coverage, one point per method and sampler, before included) when the rows hold coverage. The
// script is the source tree's unless the environment variable GRASPFLOW_PLOT_SCRIPT names another.
// Fails with the script's exit status and output if it fails, and says to run tools/install-deps
// when python3 or matplotlib is missing.
void write_plots(const std::filesystem::path& results_json, const std::filesystem::path& out_dir);

}  // namespace graspflow::bench
