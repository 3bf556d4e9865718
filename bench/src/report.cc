#include "graspflow/bench/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/child_process.h"
#include "graspflow/core/error.h"
#include "graspflow/core/provenance.h"
#include "graspflow/core/version.h"

namespace graspflow::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Json = nlohmann::ordered_json;
using Setting = std::pair<std::string, std::string>;  // (sampler, classifiers)

double ratio(double num, double den) { return den > 0 ? num / den : kNaN; }

// Every later step pairs rows by object, so one object may appear once per method and setting.
void require_unique_rows(const std::vector<BenchRow>& rows) {
  std::set<std::tuple<std::string, std::string, std::string, std::string>> seen;
  for (const BenchRow& r : rows)
    if (!seen.emplace(r.object, r.sampler, r.classifiers, r.method).second)
      fail("benchmark rows", "two rows for object '{}' (sampler {}, classifiers {}, method {})",
           r.object, r.sampler, r.classifiers, r.method);
}

// Keys in order of first appearance.
template <class Key>
std::size_t index_of(std::vector<Key>& keys, const Key& key) {
  const auto it = std::find(keys.begin(), keys.end(), key);
  if (it != keys.end()) return static_cast<std::size_t>(it - keys.begin());
  keys.push_back(key);
  return keys.size() - 1;
}

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
Json number(const std::optional<double>& v) { return v ? number(*v) : Json(nullptr); }
Json count(std::int64_t v) { return v < 0 ? Json(nullptr) : Json(v); }  // -1: not computed

Json to_json(const Summary& s) {
  return {{"n", s.n},           {"median", number(s.median)}, {"q1", number(s.q1)},
          {"q3", number(s.q3)}, {"mean", number(s.mean)},     {"sd", number(s.sd)}};
}

Json to_json(const PairedTest& t) {
  return {{"n", t.n},
          {"statistic", number(t.statistic)},
          {"p_value", number(t.p_value)},
          {"method", t.method}};
}

Json to_json(const BenchRow& r) {
  return {{"object", r.object},
          {"category", r.category},
          {"sampler", r.sampler},
          {"method", r.method},
          {"classifiers", r.classifiers},
          {"grasps", r.grasps},
          {"stable_before", r.stable_before},
          {"stable_after", r.stable_after},
          {"success_before", r.success_before},
          {"success_after", r.success_after},
          {"executable_after", r.executable_after < 0 ? Json(nullptr) : Json(r.executable_after)},
          {"stable_executable_after",
           r.stable_executable_after < 0 ? Json(nullptr) : Json(r.stable_executable_after)},
          {"relative_improvement", number(r.relative_improvement)},
          {"value_evaluations", r.value_evaluations},
          {"gradient_evaluations", r.gradient_evaluations},
          {"cost_units", number(r.cost_units)},
          {"budget_cost_units", number(r.budget_cost_units)},
          {"wall_s", number(r.wall_s)},
          {"budget_wall_s", number(r.budget_wall_s)},
          {"note", r.note},
          {"skipped", r.skipped},
          {"reference_held", count(r.reference_held)},
          {"reference_successes", count(r.reference_successes)},
          {"coverage_before", number(r.coverage_before)},
          {"coverage_after", number(r.coverage_after)},
          {"distinct_before", count(r.distinct_before)},
          {"distinct_after", count(r.distinct_after)}};
}

Json to_json(const GroupSummary& g) {
  return {{"sampler", g.sampler},
          {"classifiers", g.classifiers},
          {"method", g.method},
          {"relative_improvement", to_json(g.relative_improvement)},
          {"objects_used", g.objects_used},
          {"objects_excluded", g.objects_excluded},
          {"objects_skipped", g.objects_skipped},
          {"excluded_objects", g.excluded_objects},
          {"grasps", g.grasps},
          {"success_before", g.success_before},
          {"success_after", g.success_after},
          {"success_rate_before", number(g.success_rate_before)},
          {"success_rate_after", number(g.success_rate_after)},
          {"coverage_before", to_json(g.coverage_before)},
          {"coverage_after", to_json(g.coverage_after)},
          {"objects_without_reference", g.objects_without_reference},
          {"distinct_before", count(g.distinct_before)},
          {"distinct_after", count(g.distinct_after)}};
}

Json to_json(const Comparison& c) {
  return {{"sampler", c.sampler},
          {"classifiers", c.classifiers},
          {"reference", c.reference},
          {"other", c.other},
          {"objects", c.objects},
          {"wilcoxon", to_json(c.wilcoxon)},
          {"t_test", to_json(c.t_test)},
          {"comparisons", c.comparisons},
          {"wilcoxon_p_bonferroni", number(c.wilcoxon_p_bonferroni)},
          {"t_p_bonferroni", number(c.t_p_bonferroni)},
          {"win_rate", number(c.win_rate)}};
}

Json to_json(const ComputeCheck& c) {
  return {{"object", c.object},
          {"sampler", c.sampler},
          {"classifiers", c.classifiers},
          {"method", c.method},
          {"reference", c.reference},
          {"cost_units", number(c.cost_units)},
          {"reference_cost_units", number(c.reference_cost_units)},
          {"cost_ratio", number(c.cost_ratio)},
          {"wall_s", number(c.wall_s)},
          {"reference_wall_s", number(c.reference_wall_s)},
          {"wall_ratio", number(c.wall_ratio)},
          {"budget_use", number(c.budget_use)}};
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// Absent or undefined numbers are empty cells.
std::string csv_number(double v) { return std::isfinite(v) ? fmt::format("{}", v) : ""; }
std::string csv_number(const std::optional<double>& v) { return v ? csv_number(*v) : ""; }
std::string csv_count(std::int64_t v) { return v < 0 ? "" : fmt::format("{}", v); }

std::string md(const std::string& s) {  // a Markdown table cell: a '|' would end the cell
  std::string out;
  for (char c : s) out += (c == '|') ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string g3(double v) { return std::isfinite(v) ? fmt::format("{:.3g}", v) : "n/a"; }
std::string percent(double v) {
  return std::isfinite(v) ? fmt::format("{:.1f} %", 100 * v) : "n/a";
}

// "median [min, max]" of the finite values.
std::string median_range(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return "n/a";
  std::sort(v.begin(), v.end());
  return fmt::format("{} [{}, {}]", g3(quantile_sorted(v, 0.5)), g3(v.front()), g3(v.back()));
}

// The coverage tables (docs/refinement-and-benchmark.md); empty when no row has coverage.
std::string coverage_markdown(const std::vector<GroupSummary>& groups,
                              const std::vector<BenchRow>& rows) {
  if (std::none_of(rows.begin(), rows.end(),
                   [](const BenchRow& r) { return r.reference_successes >= 0; }))
    return "";
  std::string out =
      "\n## Coverage\n\n"
      "Per object, the share of its reference grasps (shake-tested candidates of the labeler's "
      "sampler that meet the row's criterion) that some successful grasp reaches, the same grasp "
      "being as in the coverage setting above: median [q1, q3] across the objects with a "
      "reference grasp. Distinct: the successful grasps left when each one that is the same "
      "grasp as an earlier kept one is dropped, summed over objects, against the successes. A "
      "method that gains success by collapsing its grasps onto a few shows lower coverage and "
      "few distinct grasps.\n\n"
      "| sampler | classifiers | method | success rate | coverage median [q1, q3] | objects | "
      "distinct / successes |\n"
      "|---|---|---|---|---|---:|---|\n";
  const auto line = [&](const GroupSummary& g, const std::string& method, double rate,
                        const Summary& c, std::int64_t distinct, std::int64_t successes) {
    out += fmt::format("| {} | {} | {} | {} | {} [{}, {}] | {} | {} / {} |\n", md(g.sampler),
                       md(g.classifiers), md(method), percent(rate), g3(c.median), g3(c.q1),
                       g3(c.q3), c.n, distinct < 0 ? "n/a" : std::to_string(distinct), successes);
  };
  std::vector<Setting> settings;  // "before" once per sampler and classifier set
  for (const GroupSummary& g : groups) {
    const std::size_t before = settings.size();
    index_of(settings, Setting{g.sampler, g.classifiers});
    if (settings.size() > before)
      line(g, "before", g.success_rate_before, g.coverage_before, g.distinct_before,
           g.success_before);
    line(g, g.method, g.success_rate_after, g.coverage_after, g.distinct_after, g.success_after);
  }

  // The reference per object: held, and meeting each classifier set's criterion.
  std::vector<std::string> objects, sets;
  std::map<std::string, std::int64_t> held;
  std::map<std::pair<std::string, std::string>, std::int64_t> reference;
  for (const BenchRow& r : rows) {
    // Skipped rows (e.g. S+E+H on an object without a handle) have no coverage to explain.
    if (r.reference_successes < 0 || r.skipped) continue;
    index_of(objects, r.object);
    index_of(sets, r.classifiers);
    held[r.object] = r.reference_held;
    reference[{r.object, r.classifiers}] = r.reference_successes;
  }
  out +=
      "\nReference grasps per object: held in the shake test, and meeting each classifier "
      "set's criterion (the coverage reference).\n\n| object | held |";
  for (const std::string& set : sets) out += fmt::format(" {} |", md(set));
  out += "\n|---|---:|";
  for (std::size_t i = 0; i < sets.size(); ++i) out += "---:|";
  out += "\n";
  std::vector<std::string> without;
  for (const std::string& object : objects) {
    out += fmt::format("| `{}` | {} |", object, held[object]);
    for (const std::string& set : sets) {
      const auto it = reference.find({object, set});
      out += it == reference.end() ? std::string(" |") : fmt::format(" {} |", it->second);
      if (it != reference.end() && it->second == 0)
        without.push_back(fmt::format("`{}` ({})", object, set));
    }
    out += "\n";
  }
  out += without.empty() ? "\nEvery object has a reference grasp.\n"
                         : fmt::format(
                               "\nNo reference grasp, so coverage undefined and left out of the "
                               "medians: {}.\n",
                               fmt::join(without, ", "));
  return out;
}

}  // namespace

std::optional<double> relative_improvement(std::int64_t success_before, std::int64_t success_after,
                                           ZeroBefore policy) {
  if (success_before < 0 || success_after < 0)
    fail("relative_improvement", "negative success count (before {}, after {})", success_before,
         success_after);
  if (success_before > 0)
    return static_cast<double>(success_after) / static_cast<double>(success_before);
  if (policy == ZeroBefore::kExclude) return std::nullopt;
  return static_cast<double>(success_after + 1) / static_cast<double>(success_before + 1);
}

void fill_relative_improvements(std::vector<BenchRow>& rows, ZeroBefore policy) {
  for (BenchRow& r : rows)
    r.relative_improvement =
        r.skipped ? std::nullopt : relative_improvement(r.success_before, r.success_after, policy);
}

std::vector<GroupSummary> summarize_groups(const std::vector<BenchRow>& rows) {
  require_unique_rows(rows);
  std::vector<std::tuple<std::string, std::string, std::string>> keys;
  std::vector<GroupSummary> groups;
  std::vector<std::vector<double>> values, covered_before, covered_after;
  const auto add_count = [](std::int64_t& sum, std::int64_t v) {
    if (v >= 0) sum = std::max<std::int64_t>(sum, 0) + v;
  };
  for (const BenchRow& r : rows) {
    const std::size_t i = index_of(keys, {r.sampler, r.classifiers, r.method});
    if (i == groups.size()) {
      GroupSummary& added = groups.emplace_back();
      added.sampler = r.sampler;
      added.classifiers = r.classifiers;
      added.method = r.method;
      values.emplace_back();
      covered_before.emplace_back();
      covered_after.emplace_back();
    }
    GroupSummary& g = groups[i];
    if (r.skipped) {
      ++g.objects_skipped;
      continue;
    }
    g.grasps += r.grasps;
    g.success_before += r.success_before;
    g.success_after += r.success_after;
    add_count(g.distinct_before, r.distinct_before);
    add_count(g.distinct_after, r.distinct_after);
    if (r.reference_successes == 0) g.objects_without_reference.push_back(r.object);
    if (r.coverage_before) covered_before[i].push_back(*r.coverage_before);
    if (r.coverage_after) covered_after[i].push_back(*r.coverage_after);
    if (r.relative_improvement) {
      values[i].push_back(*r.relative_improvement);
    } else {
      g.excluded_objects.push_back(r.object);
    }
  }
  for (std::size_t i = 0; i < groups.size(); ++i) {
    GroupSummary& g = groups[i];
    g.relative_improvement = summarize(values[i]);
    g.coverage_before = summarize(covered_before[i]);
    g.coverage_after = summarize(covered_after[i]);
    g.objects_used = values[i].size();
    g.objects_excluded = g.excluded_objects.size();
    g.success_rate_before = ratio(static_cast<double>(g.success_before), g.grasps);
    g.success_rate_after = ratio(static_cast<double>(g.success_after), g.grasps);
  }
  return groups;
}

std::vector<MethodPair> default_method_pairs() { return {{"kl", ""}, {"logd", "mh"}}; }

std::vector<Comparison> compare_methods(const std::vector<BenchRow>& rows,
                                        const std::vector<MethodPair>& pairs) {
  require_unique_rows(rows);
  std::vector<Setting> settings;
  std::vector<std::vector<std::string>> methods;  // per setting, in order of first appearance
  std::vector<std::vector<std::string>> objects;  // per setting, in order of first appearance
  std::map<std::tuple<std::string, std::string, std::string, std::string>, double> value;
  for (const BenchRow& r : rows) {
    if (r.skipped) continue;
    const std::size_t s = index_of(settings, {r.sampler, r.classifiers});
    if (s == methods.size()) {
      methods.emplace_back();
      objects.emplace_back();
    }
    index_of(methods[s], r.method);
    index_of(objects[s], r.object);
    if (r.relative_improvement)
      value[{r.sampler, r.classifiers, r.method, r.object}] = *r.relative_improvement;
  }

  std::vector<Comparison> out;
  for (std::size_t s = 0; s < settings.size(); ++s) {
    const auto& [sampler, classifiers] = settings[s];
    const auto present = [&](const std::string& m) {
      return std::find(methods[s].begin(), methods[s].end(), m) != methods[s].end();
    };
    std::set<std::pair<std::string, std::string>> done;  // unordered pairs already compared
    const auto add = [&](const std::string& ref, const std::string& other) {
      if (ref == other || !present(ref) || !present(other)) return;
      if (!done.insert(std::minmax(ref, other)).second) return;
      Comparison c;
      c.sampler = sampler;
      c.classifiers = classifiers;
      c.reference = ref;
      c.other = other;
      std::vector<double> x, y;
      std::size_t wins = 0;
      for (const std::string& object : objects[s]) {
        const auto a = value.find({sampler, classifiers, ref, object});
        const auto b = value.find({sampler, classifiers, other, object});
        if (a == value.end() || b == value.end()) continue;
        c.objects.push_back(object);
        x.push_back(a->second);
        y.push_back(b->second);
        if (a->second > b->second) ++wins;
      }
      c.wilcoxon = wilcoxon_signed_rank(x, y);
      c.t_test = paired_t_test(x, y);
      c.win_rate = ratio(static_cast<double>(wins), static_cast<double>(x.size()));
      out.push_back(std::move(c));
    };
    for (const MethodPair& p : pairs) {
      if (!p.other.empty()) {
        add(p.reference, p.other);
        continue;
      }
      for (const std::string& m : methods[s]) add(p.reference, m);
    }
  }
  for (Comparison& c : out) {
    c.comparisons = out.size();
    c.wilcoxon_p_bonferroni = bonferroni(c.wilcoxon.p_value, out.size());
    c.t_p_bonferroni = bonferroni(c.t_test.p_value, out.size());
  }
  return out;
}

std::vector<ComputeCheck> compute_checks(const std::vector<BenchRow>& rows,
                                         const std::string& reference) {
  require_unique_rows(rows);
  std::map<std::tuple<std::string, std::string, std::string>, const BenchRow*> flow;
  for (const BenchRow& r : rows)
    if (!r.skipped && r.method == reference) flow[{r.object, r.sampler, r.classifiers}] = &r;
  std::vector<ComputeCheck> out;
  for (const BenchRow& r : rows) {
    if (r.skipped || r.method == reference) continue;
    const auto it = flow.find({r.object, r.sampler, r.classifiers});
    if (it == flow.end()) continue;
    const BenchRow& f = *it->second;
    out.push_back({r.object, r.sampler, r.classifiers, r.method, reference, r.cost_units,
                   f.cost_units, ratio(r.cost_units, f.cost_units), r.wall_s, f.wall_s,
                   ratio(r.wall_s, f.wall_s), ratio(r.cost_units, r.budget_cost_units)});
  }
  return out;
}

void write_results_json(const std::filesystem::path& path, const BenchReport& report) {
  Json j;
  j["schema"] = kBenchSchema;
  j["schema_version"] = kBenchSchemaVersion;
  j["title"] = report.title;
  j["config"] = report.config_yaml;
  j["seed"] = report.seed;
  j["settings"] = Json::array();
  for (const auto& [key, value] : report.settings) j["settings"].push_back({key, value});
  j["versions"] = {{"graspflow", project_version()},
                   {"project_revision", project_revision()},
                   {"hdf5", hdf5_version()}};
  j["rows"] = Json::array();
  for (const BenchRow& r : report.rows) j["rows"].push_back(to_json(r));
  j["summary"] = Json::array();
  for (const GroupSummary& g : summarize_groups(report.rows)) j["summary"].push_back(to_json(g));
  j["comparisons"] = Json::array();
  for (const Comparison& c : compare_methods(report.rows, report.method_pairs))
    j["comparisons"].push_back(to_json(c));
  j["compute_checks"] = Json::array();
  for (const ComputeCheck& c : compute_checks(report.rows))
    j["compute_checks"].push_back(to_json(c));
  j["images"] = report.images;
  write_file_atomically(path, j.dump(2) + "\n");
}

void write_results_csv(const std::filesystem::path& path, const std::vector<BenchRow>& rows) {
  std::string out =
      "object,category,sampler,method,classifiers,grasps,stable_before,stable_after,"
      "success_before,success_after,executable_after,stable_executable_after,"
      "relative_improvement,value_evaluations,"
      "gradient_evaluations,cost_units,budget_cost_units,wall_s,budget_wall_s,note,skipped,"
      "reference_held,reference_successes,coverage_before,coverage_after,distinct_before,"
      "distinct_after\n";
  for (const BenchRow& r : rows) {
    const std::string executable =
        r.executable_after < 0 ? "" : fmt::format("{}", r.executable_after);
    const std::string stable_executable =
        r.stable_executable_after < 0 ? "" : fmt::format("{}", r.stable_executable_after);
    const std::string ri = r.relative_improvement ? csv_number(*r.relative_improvement) : "";
    out += fmt::format(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
        csv_field(r.object), csv_field(r.category), csv_field(r.sampler), csv_field(r.method),
        csv_field(r.classifiers), r.grasps, r.stable_before, r.stable_after, r.success_before,
        r.success_after, executable, stable_executable, ri, r.value_evaluations,
        r.gradient_evaluations, csv_number(r.cost_units), csv_number(r.budget_cost_units),
        csv_number(r.wall_s), csv_number(r.budget_wall_s), csv_field(r.note),
        r.skipped ? "true" : "false", csv_count(r.reference_held), csv_count(r.reference_successes),
        csv_number(r.coverage_before), csv_number(r.coverage_after), csv_count(r.distinct_before),
        csv_count(r.distinct_after));
  }
  write_file_atomically(path, out);
}

void write_markdown_report(const std::filesystem::path& path, const BenchReport& report) {
  const auto groups = summarize_groups(report.rows);
  const auto comparisons = compare_methods(report.rows, report.method_pairs);
  const auto checks = compute_checks(report.rows);
  std::string out = fmt::format("# {}\n\n", report.title);
  for (const auto& [key, value] : report.settings) out += fmt::format("- {}: {}\n", key, value);
  out += fmt::format("- seed: {}\n- graspflow {} ({})\n\n", report.seed, project_version(),
                     project_revision());

  out +=
      "## Relative improvement\n\n"
      "Per object: successful grasps after refinement / before. Objects left without a ratio "
      "(no success before) are excluded and listed below; success rates are pooled over all "
      "objects run (sum of successes / sum of grasps).\n\n"
      "| sampler | classifiers | method | objects | median [q1, q3] | mean ± sd | "
      "success rate before → after | excluded |\n"
      "|---|---|---|---:|---|---|---|---:|\n";
  for (const GroupSummary& g : groups) {
    const Summary& s = g.relative_improvement;
    out += fmt::format("| {} | {} | {} | {} | {} [{}, {}] | {} ± {} | {} → {} | {} |\n",
                       md(g.sampler), md(g.classifiers), md(g.method), g.objects_used, g3(s.median),
                       g3(s.q1), g3(s.q3), g3(s.mean), g3(s.sd), percent(g.success_rate_before),
                       percent(g.success_rate_after), g.objects_excluded);
  }

  out += coverage_markdown(groups, report.rows);

  out += fmt::format(
      "\n## Method comparisons\n\n"
      "Two-sided paired tests of per-object relative improvement (reference - other); "
      "Bonferroni over the m = {} comparisons of this report. Win rate: objects where the "
      "reference is strictly better.\n\n"
      "| sampler | classifiers | reference | other | objects | win rate | Wilcoxon p | t-test p | "
      "Wilcoxon p, Bonferroni | t-test p, Bonferroni |\n"
      "|---|---|---|---|---:|---|---:|---:|---:|---:|\n",
      comparisons.size());
  for (const Comparison& c : comparisons) {
    const std::size_t n = c.objects.size();
    const auto wins = static_cast<std::size_t>(std::lround(c.win_rate * static_cast<double>(n)));
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", md(c.sampler),
                       md(c.classifiers), md(c.reference), md(c.other), n,
                       n ? fmt::format("{} ({}/{})", g3(c.win_rate), wins, n) : "n/a",
                       g3(c.wilcoxon.p_value), g3(c.t_test.p_value), g3(c.wilcoxon_p_bonferroni),
                       g3(c.t_p_bonferroni));
  }

  out +=
      "\n## Compute\n\n"
      "Per object, the method's cost units and wall time over the kl flow's on the same "
      "object: median [min, max] over objects.\n\n"
      "| sampler | classifiers | method | objects | cost / flow cost | wall / flow wall |\n"
      "|---|---|---|---:|---|---|\n";
  std::vector<std::tuple<std::string, std::string, std::string>> keys;
  std::vector<std::pair<std::vector<double>, std::vector<double>>> ratios;
  for (const ComputeCheck& c : checks) {
    const std::size_t i = index_of(keys, {c.sampler, c.classifiers, c.method});
    if (i == ratios.size()) ratios.emplace_back();
    ratios[i].first.push_back(c.cost_ratio);
    ratios[i].second.push_back(c.wall_ratio);
  }
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const auto& [sampler, classifiers, method] = keys[i];
    out += fmt::format("| {} | {} | {} | {} | {} | {} |\n", md(sampler), md(classifiers),
                       md(method), ratios[i].first.size(), median_range(ratios[i].first),
                       median_range(ratios[i].second));
  }

  out += "\n## Excluded and skipped objects\n\n";
  bool any = false;
  for (const BenchRow& r : report.rows) {
    if (!r.skipped && r.relative_improvement) continue;
    const std::string reason = r.skipped ? (r.note.empty() ? std::string("skipped") : r.note)
                                         : "excluded: no success before refinement" +
                                               (r.note.empty() ? "" : "; " + r.note);
    out += fmt::format("- `{}` ({}, {}, {}): {}\n", r.object, r.sampler, r.classifiers, r.method,
                       reason);
    any = true;
  }
  if (!any) out += "None.\n";

  if (!report.images.empty()) out += "\n## Figures\n\n";
  for (const std::string& image : report.images)
    out += fmt::format("![{}]({})\n\n", std::filesystem::path(image).stem().string(), image);
  write_file_atomically(path, out);
}

void write_plots(const std::filesystem::path& results_json, const std::filesystem::path& out_dir) {
  const char* env = std::getenv("GRASPFLOW_PLOT_SCRIPT");
  const std::string script = (env && *env) ? env : GRASPFLOW_PLOT_SCRIPT_DEFAULT;
  if (!std::filesystem::is_regular_file(script))
    fail("write_plots", "plot script {} not found (GRASPFLOW_PLOT_SCRIPT overrides it)", script);
  require_writable_dir(out_dir, true);
  run_python_script("write_plots", script, {results_json.string(), out_dir.string()});
}

}  // namespace graspflow::bench
