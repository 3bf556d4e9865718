// Comparing two label files of the same grasp poses (graspflow compare): simulators, protocol
// versions, ACRONYM's FleX labels against ours.
//
// Inputs, detected by content:
//   graspflow shard (root attribute schema = graspflow.shard): shards, merged datasets and the
//     output of `graspflow label --poses`; /label (1 = held) and /outcome per row, the object of
//     each row through /object_index and /objects/name
//   ACRONYM file (/grasps/transforms): /grasps/qualities/<group>/object_in_gripper (0/1) for one
//     or more quality groups (flex, mujoco, ...), /object/com
// Labels are binary: held, or not held ("dropped": dropped, collision, empty and sim_unstable
// all count as not held, as ACRONYM's object_in_gripper = 0 does).
//
// Rows are matched in order (a shard's rows of one object sorted by grasp_index); the poses must
// agree entry by entry, or compare fails naming both files and the row.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/core/pose.h"

namespace graspflow::dataset {

inline constexpr const char* kCompareSchema = "graspflow.compare";
inline constexpr std::int64_t kCompareSchemaVersion = 1;

// The labels of one file, in row order.
struct LabelSet {
  std::filesystem::path file;
  std::string format;   // "graspflow.shard" or "acronym"
  std::string quality;  // ACRONYM: the quality group read; empty for shards
  std::string object;   // shards: the selected object's name; ACRONYM: empty
  std::vector<Pose> X_OG;
  std::vector<std::int8_t> held;     // 1 held, 0 not held
  std::vector<std::int8_t> outcome;  // shards: sim::Outcome per row; empty for ACRONYM
  std::optional<Vec3> com_O;         // ACRONYM: /object/com, m in O
};

struct LabelReadOptions {
  std::string quality;  // ACRONYM quality group; empty: the file's only group
  std::string object;   // shards: the object whose rows to read; empty: the only object
};

// Reads a shard or an ACRONYM file. Errors (Error) name the file, the dataset or option and the
// problem: a missing file, neither format, a missing or ambiguous quality group, an ambiguous or
// unknown object, labels other than 0/1.
LabelSet read_labels(const std::filesystem::path& file, const LabelReadOptions& options = {});

// Fails unless a and b hold the same number of poses and every entry of every X_OG agrees to
// `tolerance`; returns the largest absolute entry difference.
double check_same_poses(const LabelSet& a, const LabelSet& b, double tolerance);

// Two raters' binary labels: the confusion matrix and what follows from it. Rates with an empty
// denominator are empty; kappa is empty when n = 0 or both raters are constant (Cohen's kappa is
// then 0/0 or meaningless).
struct Agreement {
  // counts[a][b]: a, b = 1 held, 0 dropped.
  std::array<std::array<std::uint64_t, 2>, 2> counts{};

  std::uint64_t n() const;
  std::optional<double> agreement() const;
  std::optional<double> kappa() const;
  std::optional<double> positive_rate_a() const;
  std::optional<double> positive_rate_b() const;
  std::optional<double> flip_held_to_dropped() const;  // P(B dropped | A held)
  std::optional<double> flip_dropped_to_held() const;  // P(B held | A dropped)
  void add(bool a_held, bool b_held) { ++counts[a_held ? 1 : 0][b_held ? 1 : 0]; }
};

// One bin [lo, hi) of a breakdown (the last bin is closed when hi is finite).
struct AgreementBin {
  double lo = 0, hi = 0;
  Agreement agreement;
};

// Bins over `edges` (ascending, at least two); the value goes to the bin with lo <= v < hi, the
// last bin also taking v == hi. Values outside every bin are dropped (count them with the total).
std::vector<AgreementBin> make_bins(const std::vector<double>& edges);
void add_to_bins(std::vector<AgreementBin>& bins, double value, bool a_held, bool b_held);

struct CompareOptions {
  double pose_tolerance = 1e-6;  // max abs difference per X_OG entry
  Vec3 down_O{0, 0, -1};         // "straight down" in O (approach angles are measured from it)
  std::optional<Vec3> com_O;     // centre of mass in O, m; empty: none known
  std::string com_source;        // where com_O comes from (for the report)
  std::vector<double> approach_edges_deg{0, 30, 60, 90, 180};
  std::vector<double> com_distance_edges_cm{0, 2, 4, 6, std::numeric_limits<double>::infinity()};
};

struct CompareReport {
  LabelSet a, b;
  std::size_t grasps = 0;
  double pose_tolerance = 0, max_pose_difference = 0;
  Agreement overall;
  Vec3 down_O{0, 0, -1};
  std::vector<AgreementBin> by_approach_deg;  // approach axis to down_O, degrees
  std::optional<Vec3> com_O;
  std::string com_source;
  std::vector<AgreementBin> by_com_distance_cm;  // pad centre to COM, cm; empty without a COM
  // Outcome counts (indexed by sim::Outcome) of the rater that said "not held" in each kind of
  // disagreement, when that rater's file records outcomes.
  std::optional<std::array<std::uint64_t, 5>> b_outcome_when_a_held_b_dropped;
  std::optional<std::array<std::uint64_t, 5>> a_outcome_when_a_dropped_b_held;
  std::vector<std::string> notes;
};

// Checks the poses (fails as check_same_poses) and computes every figure.
CompareReport compare_labels(const LabelSet& a, const LabelSet& b, const CompareOptions& options);

// Angle between the grasp's approach axis (z of G) and `down_O`, degrees in [0, 180], rounded to
// 1e-9 degrees (so a horizontal approach is 90, not 90 - 1e-14, whatever the rounding).
double approach_angle_deg(const Pose& X_OG, const Vec3& down_O);
// Distance from the pad centre (TCP, z = grasp_frame::kTcpZ in G) to `com_O`, m.
double pad_to_com_distance_m(const Pose& X_OG, const Vec3& com_O);

// The report as a readable text table, and as JSON (schema graspflow.compare, version 1).
std::string format_compare_text(const CompareReport& report);
std::string format_compare_json(const CompareReport& report);

// A folder of ACRONYM files (graspflow compare --acronym DIR, typically the output of
// graspflow label --acronym), two quality groups of each file compared: the figures per file
// and pooled over the files (the sum of their confusion matrices).
inline constexpr const char* kFolderCompareSchema = "graspflow.compare_acronym";
inline constexpr std::int64_t kFolderCompareSchemaVersion = 1;

struct FolderCompareFile {
  std::string file;  // name in the folder
  Agreement agreement;
};
struct FolderCompareReport {
  std::filesystem::path dir;
  std::string quality_a, quality_b;
  double pose_tolerance = 0;
  std::vector<FolderCompareFile> files;
  // Files that could not be compared (no such quality group, not an ACRONYM file...): the file
  // and the reason.
  std::vector<std::pair<std::string, std::string>> skipped;
  Agreement pooled;
};
// Compares quality_a with quality_b in every *.h5 of `dir` (sorted by name). Fails if `dir` is
// not a folder or holds no *.h5; a file that cannot be compared is listed in `skipped`.
FolderCompareReport compare_acronym_folder(const std::filesystem::path& dir,
                                           const std::string& quality_a,
                                           const std::string& quality_b, double pose_tolerance);
// As text (a table of the files and the pooled row) and JSON (schema graspflow.compare_acronym,
// version 1; docs/output-formats.md, "Folder comparison").
std::string format_folder_compare_text(const FolderCompareReport& report);
std::string format_folder_compare_json(const FolderCompareReport& report);

}  // namespace graspflow::dataset
