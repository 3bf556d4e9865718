#include "graspflow/dataset/label_compare.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>

#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/dataset/acronym_relabel.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/grasp_io.h"

namespace graspflow::dataset {

using sim::GraspRecord;
using sim::kOutcomeCount;
using sim::Outcome;
namespace {

using json = nlohmann::json;

constexpr const char* kQualities = "grasps/qualities";
static_assert(kOutcomeCount == 5, "CompareReport's outcome counts are sized for 5 outcomes");

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out;
}

// Shard rows of one object, in grasp_index order.
LabelSet read_shard_labels(const std::filesystem::path& file, const LabelReadOptions& options) {
  if (!options.quality.empty())
    fail(file.string(), "is a graspflow shard, which has no quality groups (quality '{}' given)",
         options.quality);
  const ShardContents contents = read_shard(file);
  std::vector<std::int8_t> label;
  {
    const h5::File f = h5::File::open_read(file);
    label = h5::read<std::int8_t>(f.root(), "label");
  }
  const std::size_t n = contents.records.size();
  if (label.size() != n)
    fail(file.string(), "dataset 'label' has {} rows, transforms has {}", label.size(), n);

  std::vector<std::int32_t> object_index;
  std::vector<std::int64_t> grasp_index;
  for (const GraspRecord& r : contents.records) {
    object_index.push_back(r.object_index);
    grasp_index.push_back(r.grasp_index);
  }
  const objects::ObjectRows selected = objects::select_object_rows(
      file.string(), contents.object_names, object_index, grasp_index, options.object);
  const std::vector<std::size_t>& rows = selected.rows;
  const std::string& object = selected.object;

  LabelSet set;
  set.file = file;
  set.format = kShardSchema.name;
  set.object = object;
  for (std::size_t i : rows) {
    if (label[i] != 0 && label[i] != 1)
      fail(file.string(), "dataset 'label' row {}: {} is not 0 or 1", i, label[i]);
    set.X_OG.push_back(contents.records[i].X_OG);
    set.held.push_back(label[i]);
    set.outcome.push_back(static_cast<std::int8_t>(contents.records[i].result.outcome));
  }
  return set;
}

// The quality groups of an ACRONYM file: subgroups of grasps/qualities with object_in_gripper.
std::vector<std::string> quality_groups(const h5::Location& root) {
  std::vector<std::string> groups;
  if (!h5::exists(root, kQualities)) return groups;
  const std::string suffix = "/object_in_gripper";
  for (const std::string& path : h5::dataset_paths(h5::group(root, kQualities)))
    if (path.size() > suffix.size() && path.ends_with(suffix) &&
        path.find('/') == path.size() - suffix.size())
      groups.push_back(path.substr(0, path.size() - suffix.size()));
  return groups;
}

LabelSet read_acronym_labels(const std::filesystem::path& file, const h5::Location& root,
                             const LabelReadOptions& options) {
  LabelSet set;
  set.file = file;
  set.format = "acronym";
  const std::vector<std::string> groups = quality_groups(root);
  if (groups.empty())
    fail(file.string(), "ACRONYM file without labels: no {}/<simulator>/object_in_gripper",
         kQualities);
  if (options.quality.empty()) {
    if (groups.size() > 1)
      fail(file.string(), "holds {} quality groups under {} ({}): choose one with --quality-a/-b",
           groups.size(), kQualities, join(groups));
    set.quality = groups[0];
  } else {
    if (std::find(groups.begin(), groups.end(), options.quality) == groups.end())
      fail(file.string(), "no quality group '{}': {}/{}/object_in_gripper is missing (groups: {})",
           options.quality, kQualities, options.quality, join(groups));
    set.quality = options.quality;
  }
  set.X_OG = objects::read_grasp_poses(root, "grasps/transforms");
  const std::string dataset = fmt::format("{}/{}/object_in_gripper", kQualities, set.quality);
  // ACRONYM's own files and ours store integers; tolerate a float copy (0.0 / 1.0).
  std::vector<double> values;
  try {
    for (std::int64_t v : h5::read<std::int64_t>(root, dataset))
      values.push_back(static_cast<double>(v));
  } catch (const Error&) {
    values = h5::read<double>(root, dataset);
  }
  if (values.size() != set.X_OG.size())
    fail(file.string(), "dataset '{}' has {} rows, grasps/transforms has {}", dataset,
         values.size(), set.X_OG.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i] != 0 && values[i] != 1)
      fail(file.string(), "dataset '{}' row {}: {} is not 0 or 1", dataset, i, values[i]);
    set.held.push_back(values[i] == 1 ? 1 : 0);
  }
  // graspflow label --acronym keeps each grasp's outcome in its own namespace.
  const std::string outcomes = fmt::format("graspflow/qualities/{}/outcome", set.quality);
  if (h5::exists(root, outcomes)) {
    const std::vector<std::int8_t> codes = h5::read<std::int8_t>(root, outcomes);
    if (codes.size() != set.X_OG.size())
      fail(file.string(), "dataset '{}' has {} rows, grasps/transforms has {}", outcomes,
           codes.size(), set.X_OG.size());
    for (std::size_t i = 0; i < codes.size(); ++i)
      if (codes[i] < 0 || codes[i] >= kOutcomeCount || (codes[i] == 0) != (set.held[i] == 1))
        fail(file.string(), "dataset '{}' row {}: outcome {} does not match object_in_gripper {}",
             outcomes, i, codes[i], set.held[i]);
    set.outcome = codes;
  }
  if (h5::exists(root, "object/com")) {
    const std::vector<double> com = h5::read<double>(root, "object/com");
    if (com.size() != 3)
      fail(file.string(), "dataset 'object/com' has {} values, not 3", com.size());
    set.com_O = Vec3(com[0], com[1], com[2]);
  }
  return set;
}

std::optional<double> ratio(std::uint64_t num, std::uint64_t den) {
  if (den == 0) return std::nullopt;
  return static_cast<double>(num) / static_cast<double>(den);
}

json optional_json(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string optional_text(const std::optional<double>& v, int decimals = 3) {
  return v ? fmt::format("{:.{}f}", *v, decimals) : std::string("n/a");
}

json agreement_json(const Agreement& a) {
  return {{"n", a.n()},
          {"agreement", optional_json(a.agreement())},
          {"kappa", optional_json(a.kappa())},
          {"confusion",
           {{"a_held_b_held", a.counts[1][1]},
            {"a_held_b_dropped", a.counts[1][0]},
            {"a_dropped_b_held", a.counts[0][1]},
            {"a_dropped_b_dropped", a.counts[0][0]}}},
          {"positive_rate_a", optional_json(a.positive_rate_a())},
          {"positive_rate_b", optional_json(a.positive_rate_b())},
          {"flip_rate_held_to_dropped", optional_json(a.flip_held_to_dropped())},
          {"flip_rate_dropped_to_held", optional_json(a.flip_dropped_to_held())}};
}

json bins_json(const std::vector<AgreementBin>& bins) {
  json out = json::array();
  for (const AgreementBin& bin : bins) {
    json j = agreement_json(bin.agreement);
    j["lo"] = bin.lo;
    j["hi"] = std::isfinite(bin.hi) ? json(bin.hi) : json(nullptr);  // null: infinity
    out.push_back(std::move(j));
  }
  return out;
}

json input_json(const LabelSet& set) {
  return {{"path", set.file.string()},
          {"format", set.format},
          {"quality", set.quality.empty() ? json(nullptr) : json(set.quality)},
          {"object", set.object.empty() ? json(nullptr) : json(set.object)},
          {"has_outcomes", !set.outcome.empty()}};
}

json outcomes_json(const std::optional<std::array<std::uint64_t, 5>>& counts) {
  if (!counts) return nullptr;
  json j = json::object();
  for (int i = 0; i < kOutcomeCount; ++i)
    j[outcome_name(static_cast<Outcome>(i))] = (*counts)[static_cast<std::size_t>(i)];
  return j;
}

std::string outcomes_text(const std::array<std::uint64_t, 5>& counts) {
  std::string out;
  for (int i = 0; i < kOutcomeCount; ++i) {
    const std::uint64_t c = counts[static_cast<std::size_t>(i)];
    if (c == 0) continue;
    out +=
        fmt::format("{}{} {}", out.empty() ? "" : ", ", outcome_name(static_cast<Outcome>(i)), c);
  }
  return out.empty() ? "none" : out;
}

std::string describe(const LabelSet& set) {
  if (set.format == "acronym") return fmt::format("ACRONYM, quality '{}'", set.quality);
  return fmt::format("graspflow shard, object '{}'", set.object);
}

std::string vec_text(const Vec3& v) {
  return fmt::format("({:g}, {:g}, {:g})", v.x(), v.y(), v.z());
}

void bins_text(std::string& out, const std::vector<AgreementBin>& bins, const char* unit) {
  out += fmt::format("  {:<12} {:>8} {:>10} {:>7} {:>7} {:>7}\n", fmt::format("bin ({})", unit),
                     "n", "agreement", "kappa", "pos A", "pos B");
  for (const AgreementBin& bin : bins) {
    const std::string hi = std::isfinite(bin.hi) ? fmt::format("{:g}", bin.hi) : "inf";
    const bool closed = std::isfinite(bin.hi) && &bin == &bins.back();
    const std::string range = fmt::format("[{:g}, {}{}", bin.lo, hi, closed ? "]" : ")");
    const Agreement& a = bin.agreement;
    out += fmt::format("  {:<12} {:>8} {:>10} {:>7} {:>7} {:>7}\n", range, a.n(),
                       optional_text(a.agreement()), optional_text(a.kappa()),
                       optional_text(a.positive_rate_a()), optional_text(a.positive_rate_b()));
  }
}

}  // namespace

LabelSet read_labels(const std::filesystem::path& file, const LabelReadOptions& options) {
  const h5::File f = h5::File::open_read(file);  // fails on a missing or non-HDF5 file
  const h5::Location root = f.root();
  if (h5::has_attr(root, "schema")) {
    const std::string schema = h5::attr_string(root, "schema");
    if (schema == kShardSchema.name) return read_shard_labels(file, options);
    if (schema == "graspflow.grasps")
      fail(file.string(), "is a graspflow grasp file (schema '{}'): poses without labels", schema);
  }
  // ACRONYM files hold one object: options.object only selects rows of shards.
  if (h5::exists(root, "grasps/transforms")) return read_acronym_labels(file, root, options);
  fail(file.string(),
       "neither a graspflow shard (root attribute 'schema' = '{}') nor an ACRONYM file (dataset "
       "'grasps/transforms')",
       kShardSchema.name);
}

double check_same_poses(const LabelSet& a, const LabelSet& b, double tolerance) {
  if (a.X_OG.size() != b.X_OG.size())
    fail("compare", "{} holds {} grasps{} but {} holds {}{}: not the same poses", a.file.string(),
         a.X_OG.size(), a.object.empty() ? "" : " of " + a.object, b.file.string(), b.X_OG.size(),
         b.object.empty() ? "" : " of " + b.object);
  double max_difference = 0;
  for (std::size_t i = 0; i < a.X_OG.size(); ++i) {
    const Eigen::Matrix4d d = (a.X_OG[i].matrix() - b.X_OG[i].matrix()).cwiseAbs();
    Eigen::Index r = 0, c = 0;
    const double worst = d.maxCoeff(&r, &c);
    if (!(worst <= tolerance))
      fail("compare",
           "{} and {} differ at row {}: X_OG[{}][{}] is {:.9g} vs {:.9g} (difference {:.3g} > "
           "tolerance {:g})",
           a.file.string(), b.file.string(), i, r, c, a.X_OG[i].matrix()(r, c),
           b.X_OG[i].matrix()(r, c), worst, tolerance);
    max_difference = std::max(max_difference, worst);
  }
  return max_difference;
}

std::uint64_t Agreement::n() const {
  return counts[0][0] + counts[0][1] + counts[1][0] + counts[1][1];
}
std::optional<double> Agreement::agreement() const {
  return ratio(counts[0][0] + counts[1][1], n());
}
std::optional<double> Agreement::positive_rate_a() const {
  return ratio(counts[1][0] + counts[1][1], n());
}
std::optional<double> Agreement::positive_rate_b() const {
  return ratio(counts[0][1] + counts[1][1], n());
}
std::optional<double> Agreement::flip_held_to_dropped() const {
  return ratio(counts[1][0], counts[1][0] + counts[1][1]);
}
std::optional<double> Agreement::flip_dropped_to_held() const {
  return ratio(counts[0][1], counts[0][0] + counts[0][1]);
}
std::optional<double> Agreement::kappa() const {
  const std::uint64_t total = n();
  if (total == 0) return std::nullopt;
  const std::uint64_t a_held = counts[1][0] + counts[1][1];
  const std::uint64_t b_held = counts[0][1] + counts[1][1];
  const bool a_constant = a_held == 0 || a_held == total;
  const bool b_constant = b_held == 0 || b_held == total;
  // Both constant: chance agreement is 1 (same label, 0/0) or 0 (opposite labels, where kappa
  // would be 0 though the raters never vary): report neither.
  if (a_constant && b_constant) return std::nullopt;
  const double pa = static_cast<double>(a_held) / total, pb = static_cast<double>(b_held) / total;
  const double observed = static_cast<double>(counts[0][0] + counts[1][1]) / total;
  const double chance = pa * pb + (1 - pa) * (1 - pb);
  return (observed - chance) / (1 - chance);
}

std::vector<AgreementBin> make_bins(const std::vector<double>& edges) {
  if (edges.size() < 2) fail("make_bins", "need at least two edges, got {}", edges.size());
  std::vector<AgreementBin> bins;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
    if (!(edges[i] < edges[i + 1]))
      fail("make_bins", "edges must ascend ({:g} then {:g})", edges[i], edges[i + 1]);
    bins.push_back({edges[i], edges[i + 1], {}});
  }
  return bins;
}

void add_to_bins(std::vector<AgreementBin>& bins, double value, bool a_held, bool b_held) {
  for (std::size_t i = 0; i < bins.size(); ++i) {
    const bool last = i + 1 == bins.size();
    if (value >= bins[i].lo && (value < bins[i].hi || (last && value == bins[i].hi))) {
      bins[i].agreement.add(a_held, b_held);
      return;
    }
  }
}

double approach_angle_deg(const Pose& X_OG, const Vec3& down_O) {
  const Vec3 approach_O = X_OG.linear().col(2).normalized();
  const double cosine = std::clamp(approach_O.dot(down_O.normalized()), -1.0, 1.0);
  const double angle_deg = std::acos(cosine) * 180.0 / std::numbers::pi;
  // Rounded to 1e-9 degrees: exactly horizontal approaches (most antipodal grasps on a box) must
  // not straddle the 90-degree edge by rounding; clamped so antiparallel axes land in the last bin.
  return std::min(180.0, std::round(angle_deg * 1e9) / 1e9);
}

double pad_to_com_distance_m(const Pose& X_OG, const Vec3& com_O) {
  const Vec3 p_O = X_OG * Vec3(0, 0, grasp_frame::kTcpZ);
  return (p_O - com_O).norm();
}

CompareReport compare_labels(const LabelSet& a, const LabelSet& b, const CompareOptions& options) {
  if (!(options.down_O.norm() > 0)) fail("down_axis", "must be a non-zero vector");
  CompareReport report;
  report.max_pose_difference = check_same_poses(a, b, options.pose_tolerance);
  report.pose_tolerance = options.pose_tolerance;
  report.grasps = a.X_OG.size();
  report.down_O = options.down_O.normalized();
  report.by_approach_deg = make_bins(options.approach_edges_deg);
  report.com_O = options.com_O;
  report.com_source = options.com_source;
  if (report.com_O) {
    report.by_com_distance_cm = make_bins(options.com_distance_edges_cm);
  } else {
    report.notes.push_back(
        "no centre of mass known (neither file is ACRONYM with /object/com, and no --objects "
        "or --com): the breakdown by pad-centre distance to the COM is omitted");
  }
  const bool b_outcomes = !b.outcome.empty(), a_outcomes = !a.outcome.empty();
  if (b_outcomes) report.b_outcome_when_a_held_b_dropped.emplace();
  if (a_outcomes) report.a_outcome_when_a_dropped_b_held.emplace();
  for (std::size_t i = 0; i < report.grasps; ++i) {
    const bool ha = a.held[i] != 0, hb = b.held[i] != 0;
    report.overall.add(ha, hb);
    add_to_bins(report.by_approach_deg, approach_angle_deg(a.X_OG[i], report.down_O), ha, hb);
    if (report.com_O)
      add_to_bins(report.by_com_distance_cm, 100 * pad_to_com_distance_m(a.X_OG[i], *report.com_O),
                  ha, hb);
    if (ha && !hb && b_outcomes)
      ++(*report.b_outcome_when_a_held_b_dropped)[static_cast<std::size_t>(b.outcome[i])];
    if (!ha && hb && a_outcomes)
      ++(*report.a_outcome_when_a_dropped_b_held)[static_cast<std::size_t>(a.outcome[i])];
  }
  report.a = a;
  report.b = b;
  return report;
}

std::string format_compare_text(const CompareReport& r) {
  std::string out;
  out += fmt::format("A: {} ({})\nB: {} ({})\n", r.a.file.string(), describe(r.a),
                     r.b.file.string(), describe(r.b));
  out += fmt::format("{} grasps, poses agree (max difference {:.3g}, tolerance {:g})\n", r.grasps,
                     r.max_pose_difference, r.pose_tolerance);
  const Agreement& o = r.overall;
  out += fmt::format("agreement {}  kappa {}  positive rate A {}  B {}\n",
                     optional_text(o.agreement()), optional_text(o.kappa()),
                     optional_text(o.positive_rate_a()), optional_text(o.positive_rate_b()));
  out += "confusion (dropped = not held: dropped, collision, empty, sim_unstable)\n";
  out += fmt::format("  {:<10} {:>10} {:>10}\n", "", "B held", "B dropped");
  out += fmt::format("  {:<10} {:>10} {:>10}\n", "A held", o.counts[1][1], o.counts[1][0]);
  out += fmt::format("  {:<10} {:>10} {:>10}\n", "A dropped", o.counts[0][1], o.counts[0][0]);
  out += fmt::format(
      "flip rates: P(B dropped | A held) = {} ({}/{}), P(B held | A dropped) = {} "
      "({}/{})\n",
      optional_text(o.flip_held_to_dropped()), o.counts[1][0], o.counts[1][0] + o.counts[1][1],
      optional_text(o.flip_dropped_to_held()), o.counts[0][1], o.counts[0][0] + o.counts[0][1]);
  if (r.b_outcome_when_a_held_b_dropped)
    out += fmt::format("A held, B dropped: B's outcomes: {}\n",
                       outcomes_text(*r.b_outcome_when_a_held_b_dropped));
  if (r.a_outcome_when_a_dropped_b_held)
    out += fmt::format("A dropped, B held: A's outcomes: {}\n",
                       outcomes_text(*r.a_outcome_when_a_dropped_b_held));
  out += fmt::format("by approach angle to the down axis {}:\n", vec_text(r.down_O));
  bins_text(out, r.by_approach_deg, "deg");
  if (r.com_O) {
    out += fmt::format("by pad-centre distance to the centre of mass {} m ({}):\n",
                       vec_text(*r.com_O), r.com_source);
    bins_text(out, r.by_com_distance_cm, "cm");
  }
  for (const std::string& note : r.notes) out += "note: " + note + "\n";
  return out;
}

std::string format_compare_json(const CompareReport& r) {
  json j = {{"schema", kCompareSchema},
            {"schema_version", kCompareSchemaVersion},
            {"a", input_json(r.a)},
            {"b", input_json(r.b)},
            {"grasps", r.grasps},
            {"pose_tolerance", r.pose_tolerance},
            {"max_pose_difference", r.max_pose_difference},
            {"overall", agreement_json(r.overall)},
            {"by_approach",
             {{"down_axis", {r.down_O.x(), r.down_O.y(), r.down_O.z()}},
              {"unit", "deg"},
              {"bins", bins_json(r.by_approach_deg)}}},
            {"disagreement_outcomes",
             {{"b_when_a_held_b_dropped", outcomes_json(r.b_outcome_when_a_held_b_dropped)},
              {"a_when_a_dropped_b_held", outcomes_json(r.a_outcome_when_a_dropped_b_held)}}},
            {"notes", r.notes}};
  if (r.com_O)
    j["by_com_distance"] = {{"com", {r.com_O->x(), r.com_O->y(), r.com_O->z()}},
                            {"com_source", r.com_source},
                            {"unit", "cm"},
                            {"bins", bins_json(r.by_com_distance_cm)}};
  else
    j["by_com_distance"] = nullptr;
  return j.dump(2) + "\n";
}

FolderCompareReport compare_acronym_folder(const std::filesystem::path& dir,
                                           const std::string& quality_a,
                                           const std::string& quality_b, double pose_tolerance) {
  FolderCompareReport report;
  report.dir = dir;
  report.quality_a = quality_a;
  report.quality_b = quality_b;
  report.pose_tolerance = pose_tolerance;
  for (const std::filesystem::path& file : list_acronym_files(dir)) {
    const std::string name = file.filename().string();
    try {
      const LabelSet a = read_labels(file, {quality_a, ""});
      const LabelSet b = read_labels(file, {quality_b, ""});
      if (a.format != "acronym") fail(file.string(), "is not an ACRONYM file ({})", a.format);
      CompareOptions options;
      options.pose_tolerance = pose_tolerance;
      const CompareReport r = compare_labels(a, b, options);
      report.files.push_back({name, r.overall});
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) report.pooled.counts[i][j] += r.overall.counts[i][j];
    } catch (const Error& e) {
      report.skipped.emplace_back(name, e.what());
    }
  }
  return report;
}

std::string format_folder_compare_text(const FolderCompareReport& r) {
  std::string out = fmt::format("{}: quality A '{}' against B '{}', {} files compared\n",
                                r.dir.string(), r.quality_a, r.quality_b, r.files.size());
  out += fmt::format("{:<40} {:>8} {:>10} {:>7} {:>7} {:>7} {:>9} {:>9}\n", "file", "n",
                     "agreement", "kappa", "pos A", "pos B", "A>B drop", "A<B held");
  auto row = [&](const std::string& name, const Agreement& a) {
    out += fmt::format("{:<40} {:>8} {:>10} {:>7} {:>7} {:>7} {:>9} {:>9}\n", name, a.n(),
                       optional_text(a.agreement()), optional_text(a.kappa()),
                       optional_text(a.positive_rate_a()), optional_text(a.positive_rate_b()),
                       a.counts[1][0], a.counts[0][1]);
  };
  for (const FolderCompareFile& f : r.files) row(f.file, f.agreement);
  row("pooled", r.pooled);
  const Agreement& p = r.pooled;
  out += fmt::format(
      "pooled confusion: A held B held {}, A held B dropped {}, A dropped B held {}, A dropped "
      "B dropped {}; flip rates P(B dropped | A held) = {}, P(B held | A dropped) = {}\n",
      p.counts[1][1], p.counts[1][0], p.counts[0][1], p.counts[0][0],
      optional_text(p.flip_held_to_dropped()), optional_text(p.flip_dropped_to_held()));
  for (const auto& [file, reason] : r.skipped) out += fmt::format("skipped {}: {}\n", file, reason);
  return out;
}

std::string format_folder_compare_json(const FolderCompareReport& r) {
  json files = json::array();
  for (const FolderCompareFile& f : r.files) {
    json j = agreement_json(f.agreement);
    j["file"] = f.file;
    files.push_back(std::move(j));
  }
  json skipped = json::array();
  for (const auto& [file, reason] : r.skipped)
    skipped.push_back({{"file", file}, {"reason", reason}});
  json pooled = agreement_json(r.pooled);
  pooled["files"] = r.files.size();
  const json j{{"schema", kFolderCompareSchema},
               {"schema_version", kFolderCompareSchemaVersion},
               {"dir", r.dir.string()},
               {"quality_a", r.quality_a},
               {"quality_b", r.quality_b},
               {"pose_tolerance", r.pose_tolerance},
               {"files", files},
               {"pooled", pooled},
               {"skipped", skipped}};
  return j.dump(2) + "\n";
}

}  // namespace graspflow::dataset
