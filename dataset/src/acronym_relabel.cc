#include "graspflow/dataset/acronym_relabel.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/hash.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/resumable_job.h"
#include "graspflow/core/version.h"
#include "graspflow/dataset/grasp_fields.h"
#include "graspflow/dataset/provenance.h"
#include "graspflow/dataset/shard.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/mesh_import.h"

namespace graspflow::dataset {

using sim::GraspRecord;
using sim::kLabelProtocolVersion;
using sim::kOutcomeCount;
using sim::LabelConfig;
using sim::Labeler;
using sim::Outcome;

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr const char* kQualityGroup = "grasps/qualities/mujoco";
constexpr const char* kOwnGroup = "graspflow";
constexpr const char* kOwnQualityGroup = "graspflow/qualities/mujoco";

// What an ACRONYM input gives the relabeling.
struct AcronymInput {
  std::vector<Pose> X_OG;
  std::string mesh_file;  // /object/file as stored
  double scale = 1, density = 150, friction = 1;
  // /object/mass, /object/com, /object/inertia when all are there: what FleX simulated.
  std::optional<objects::MassProperties> mass;
  bool has_mujoco = false;
};

double positive_scalar(const h5::Location& root, const std::string& name) {
  const std::vector<double> values = h5::read<double>(root, name);
  if (values.size() != 1)
    fail(root.file, "dataset '{}' holds {} values, not one", name, values.size());
  if (!std::isfinite(values[0]) || values[0] <= 0)
    fail(root.file, "dataset '{}' is {}, not a positive number", name, values[0]);
  return values[0];
}

// Reads and checks the layout (REFERENCE.md, docs/output-formats.md: ACRONYM's layout); errors
// name the file and the dataset.
AcronymInput read_acronym_input(const fs::path& file) {
  const h5::File h5file = h5::File::open_read(file);
  const h5::Location root = h5file.root();
  AcronymInput in;
  if (!h5::exists(root, "grasps/transforms"))
    fail(file.string(), "not an ACRONYM file: no dataset 'grasps/transforms'");
  in.X_OG = objects::read_grasp_poses(root, "grasps/transforms");
  if (in.X_OG.empty()) fail(file.string(), "dataset 'grasps/transforms' holds no grasps");
  if (!h5::exists(root, "object/file"))
    fail(file.string(), "not an ACRONYM file: no dataset 'object/file' (the mesh)");
  in.mesh_file = h5::read_string(root, "object/file");
  if (in.mesh_file.empty()) fail(file.string(), "dataset 'object/file' is empty");
  in.scale = positive_scalar(root, "object/scale");
  in.density = positive_scalar(root, "object/density");
  in.friction = positive_scalar(root, "object/friction");
  if (h5::exists(root, "object/mass") && h5::exists(root, "object/com") &&
      h5::exists(root, "object/inertia")) {
    objects::MassProperties mass;
    mass.mass_kg = positive_scalar(root, "object/mass");
    mass.volume_m3 = mass.mass_kg / in.density;
    const std::vector<double> com = h5::read<double>(root, "object/com");
    const std::vector<double> inertia = h5::read<double>(root, "object/inertia");
    if (com.size() != 3)
      fail(file.string(), "dataset 'object/com' holds {} values, not 3", com.size());
    if (inertia.size() != 9)
      fail(file.string(), "dataset 'object/inertia' holds {} values, not 9 (3 x 3)",
           inertia.size());
    mass.com = Vec3(com[0], com[1], com[2]);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) mass.inertia_about_com(r, c) = inertia[3 * r + c];
    const Eigen::SelfAdjointEigenSolver<Mat3> eigen(mass.inertia_about_com);
    if (!mass.com.allFinite() || !mass.inertia_about_com.allFinite() ||
        !mass.inertia_about_com.isApprox(mass.inertia_about_com.transpose(), 1e-9) ||
        !(eigen.eigenvalues().minCoeff() > 0))
      fail(file.string(),
           "datasets 'object/com' and 'object/inertia' are not a centre of mass and a symmetric "
           "positive definite inertia");
    in.mass = mass;
  }
  if (h5::exists(root, "grasps/qualities")) {
    const h5::Location qualities = h5::group(root, "grasps/qualities");
    for (const std::string& path : h5::dataset_paths(qualities)) {
      const std::vector<hsize_t> shape = h5::dims(qualities, path);
      if (shape.empty() || shape[0] != in.X_OG.size())
        fail(file.string(), "dataset 'grasps/qualities/{}' has {} rows, grasps/transforms has {}",
             path, shape.empty() ? 0 : shape[0], in.X_OG.size());
    }
  }
  in.has_mujoco = h5::exists(root, kQualityGroup);
  return in;
}

fs::path resolve_mesh(const fs::path& meshes_dir, const std::string& mesh_file) {
  const fs::path p(mesh_file);
  return p.is_absolute() ? p : meshes_dir / p;
}

// Keys of content_digests outside the groups graspflow writes.
bool is_ours(const std::string& key) {
  for (const std::string_view prefix :
       {std::string_view(kQualityGroup), std::string_view(kOwnGroup)})
    if (key.starts_with(prefix) &&
        (key.size() == prefix.size() || key[prefix.size()] == '/' || key[prefix.size()] == '@'))
      return true;
  return false;
}
std::map<std::string, std::string> digests_not_ours(const h5::Location& root) {
  std::map<std::string, std::string> out;
  for (auto& [key, digest] : h5::content_digests(root))
    if (!is_ours(key)) out.emplace(key, digest);
  return out;
}

// Whether `output` is a file this command wrote (its mujoco group carries our schema); a file
// HDF5 cannot read counts as ours (a damaged output: redone, as damaged shards are).
bool written_by_relabel(const fs::path& output) {
  try {
    const h5::File file = h5::File::open_read(output);
    const h5::Location root = file.root();
    if (!h5::exists(root, kQualityGroup)) return false;
    const h5::Location q = h5::group(root, kQualityGroup);
    return h5::has_schema(q, kRelabelSchema);
  } catch (const Error&) {
    return true;
  }
}

std::uint64_t held_in_output(const fs::path& output) {
  const h5::File file = h5::File::open_read(output);
  std::uint64_t held = 0;
  for (std::int64_t v : h5::read<std::int64_t>(
           file.root(), std::string(kQualityGroup) + "/" +
                            grasp_field("label").name_in(FieldGroup::kAcronymQualities)))
    held += v == 1;
  return held;
}

struct Provenance {
  std::string config_yaml, source_file, source_digest, mesh_file, mesh_path, mesh_digest;
  std::uint64_t seed = 0;
  objects::DecompositionReport mesh_report;
  std::string mass_from;  // "file" (/object/mass, com, inertia) or "mesh"
};

void write_output(const fs::path& input, const fs::path& final_path,
                  const std::vector<GraspRecord>& records, const Provenance& p, int deflate_level) {
  AtomicOutput out(final_path);
  std::error_code ec;
  fs::copy_file(input, out.temp_path(), fs::copy_options::overwrite_existing, ec);
  if (ec) fail(out.temp_path().string(), "cannot copy {} here: {}", input.string(), ec.message());
  // A read-only input gives a read-only copy; the copy is ours to add to.
  fs::permissions(out.temp_path(), fs::perms::owner_read | fs::perms::owner_write,
                  fs::perm_options::add, ec);
  {
    h5::File file = h5::File::open_write(out.temp_path());
    const h5::Location root = file.root();
    // --replace-quality: the input's own mujoco group goes (the rest stays as it was).
    if (h5::exists(root, kQualityGroup)) h5::remove(root, kQualityGroup);
    if (h5::exists(root, kOwnQualityGroup)) h5::remove(root, kOwnQualityGroup);
    h5::WriteOptions options;
    options.deflate_level = deflate_level;
    // ACRONYM's qualities and graspflow's own fields, as the field table names and types them.
    const h5::Location q = h5::group(root, kQualityGroup);
    write_grasp_fields(q, FieldGroup::kAcronymQualities, records, options);
    h5::stamp_schema(q, kRelabelSchema);
    write_label_protocol(q);
    h5::set_attr(
        q, "simulator",
        fmt::format("graspflow {} shake test in MuJoCo {}", project_version(), mujoco_version()));
    h5::set_attr(q, "config", p.config_yaml);
    h5::set_attr(q, "seed", static_cast<std::int64_t>(p.seed));
    h5::set_attr(q, "source_file", p.source_file);
    h5::set_attr(q, "source_digest", p.source_digest);
    h5::set_attr(q, "mesh_file", p.mesh_file);
    h5::set_attr(q, "mesh_digest", p.mesh_digest);
    h5::set_attr(q, "mesh_method", p.mesh_report.method);
    h5::set_attr(q, "mesh_parts", static_cast<std::int64_t>(p.mesh_report.part_count));
    h5::set_attr(q, "mass_from", p.mass_from);
    write_value_names(q, FieldGroup::kRelabelOwn);  // outcome_names: the own group's codes
    write_version_attributes(q);
    const h5::Location own = h5::group(root, kOwnQualityGroup);
    write_grasp_fields(own, FieldGroup::kRelabelOwn, records, options);
    write_value_names(own, FieldGroup::kRelabelOwn);
    h5::set_content_digests(q);
    h5::set_content_digests(h5::group(root, kOwnGroup));
    file.close();
  }
  out.commit();
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

std::vector<fs::path> list_acronym_files(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir.string(), "not a folder");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().extension() == ".h5" && entry.is_regular_file()) files.push_back(entry.path());
  if (ec) fail(dir.string(), "cannot list the folder: {}", ec.message());
  if (files.empty()) fail(dir.string(), "holds no ACRONYM files (*.h5)");
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<fs::path> task_files(const std::vector<fs::path>& files, int index, int count) {
  std::vector<fs::path> out;
  for (std::size_t k = static_cast<std::size_t>(index); k < files.size();
       k += static_cast<std::size_t>(count))
    out.push_back(files[k]);
  return out;
}

std::string relabel_output_problem(const fs::path& input, const fs::path& output,
                                   const fs::path& meshes_dir, const std::string& config_yaml) {
  try {
    if (!fs::exists(output)) return "no output yet";
    const h5::File out_file = h5::File::open_read(output);
    const h5::Location out = out_file.root();
    if (!h5::exists(out, kQualityGroup)) return fmt::format("it has no {} group", kQualityGroup);
    const h5::Location q = h5::group(out, kQualityGroup);
    if (!h5::has_schema(q, kRelabelSchema))
      return fmt::format("its {} group was not written by graspflow label --acronym",
                         kQualityGroup);
    if (h5::attr_int(q, "schema_version") != kRelabelSchema.version)
      return fmt::format("it was written with schema version {}",
                         h5::attr_int(q, "schema_version"));
    if (const int protocol = read_label_protocol(q); protocol != kLabelProtocolVersion)
      return fmt::format(
          "it was labeled under label protocol {}, this graspflow labels under protocol {}",
          protocol, kLabelProtocolVersion);
    if (h5::attr_string(q, "source_digest") != file_digest(input))
      return "it was made from another version of the input file (source_digest differs)";
    if (const std::string difference =
            label_config_difference(h5::attr_string(q, "config"), config_yaml);
        !difference.empty())
      return fmt::format("it was made with another label config ({})", difference);
    const h5::File in_file = h5::File::open_read(input);
    const fs::path mesh = resolve_mesh(meshes_dir, h5::read_string(in_file.root(), "object/file"));
    if (!fs::exists(mesh)) return fmt::format("its mesh {} is missing", mesh.string());
    if (h5::attr_string(q, "mesh_digest") != file_digest(mesh))
      return fmt::format("it was made from another version of the mesh {}", mesh.string());
    if (const std::string problem = h5::digest_problem(q); !problem.empty())
      return fmt::format("{}: {}", kQualityGroup, problem);
    if (!h5::exists(out, kOwnQualityGroup)) return fmt::format("it has no {} group", kOwnGroup);
    if (const std::string problem = h5::digest_problem(h5::group(out, kOwnGroup)); !problem.empty())
      return fmt::format("{}: {}", kOwnGroup, problem);
    const auto expected = digests_not_ours(in_file.root());
    const auto actual = digests_not_ours(out);
    if (expected != actual) {
      for (const auto& [key, digest] : expected) {
        const auto it = actual.find(key);
        if (it == actual.end()) return fmt::format("'{}' of the input is missing", key);
        if (it->second != digest) return fmt::format("'{}' differs from the input's", key);
      }
      return "it holds datasets or attributes the input does not";
    }
    return "";
  } catch (const Error& e) {
    return fmt::format("unreadable ({})", e.what());
  }
}

const char* relabel_status_name(RelabelStatus status) { return kRelabelStatusNames.name(status); }

std::size_t RelabelSummary::count(RelabelStatus status) const {
  return static_cast<std::size_t>(std::count_if(
      files.begin(), files.end(), [&](const RelabelFileResult& f) { return f.status == status; }));
}

fs::path relabel_report_path(const fs::path& out_dir, int task_index, int task_count) {
  if (task_count <= 1) return out_dir / "relabel_report.json";
  return out_dir / fmt::format("relabel_report-task-{:05}-of-{:05}.json", task_index, task_count);
}

namespace {

// Relabels one input into `output` (written atomically); errors name the file and the problem.
void relabel_file(const fs::path& input, const fs::path& output, const LabelConfig& config,
                  const std::string& config_yaml, const RelabelOptions& options, Progress& progress,
                  RelabelFileResult& r) {
  const AcronymInput in = read_acronym_input(input);
  r.grasps = in.X_OG.size();
  if (in.has_mujoco && !options.replace_quality)
    fail(input.string(),
         "already has a {} group; give --replace-quality to relabel it and replace that group",
         kQualityGroup);
  const fs::path mesh = resolve_mesh(options.meshes_dir, in.mesh_file);
  r.mesh = mesh.string();
  if (!fs::exists(mesh))
    fail(input.string(), "its mesh '{}' (dataset 'object/file') is missing: no file {}",
         in.mesh_file, mesh.string());
  objects::MeshImportOptions import;
  import.scale = in.scale;
  import.density_kg_m3 = in.density;
  import.friction = in.friction;
  objects::ImportedObject imported = [&] {
    try {
      return objects::import_mesh(mesh, import);
    } catch (const Error& e) {
      fail(input.string(), "its mesh could not be imported: {}", e.what());
    }
  }();
  // The file's mass properties where it gives them (what its FleX labels were simulated
  // with), else the mesh's: our own export round-trips exactly only so, since an imported
  // object's mass comes from its mesh and its re-import's from the parts.
  if (in.mass) imported.object.mass = *in.mass;
  Provenance prov;
  prov.mass_from = in.mass ? "file" : "mesh";
  prov.config_yaml = config_yaml;
  prov.seed = config.seed;
  prov.source_file = r.file;
  prov.source_digest = file_digest(input);
  prov.mesh_file = in.mesh_file;
  prov.mesh_path = mesh.string();
  prov.mesh_digest = file_digest(mesh);
  prov.mesh_report = imported.report;
  Labeler labeler({std::move(imported.object)}, config);
  const std::vector<GraspRecord> records =
      labeler.label_poses(0, in.X_OG, sim::count_outcomes(progress));
  write_output(input, output, records, prov, config.shards.deflate_level);
  r.status = RelabelStatus::kRelabeled;
  for (const GraspRecord& record : records) {
    r.held += record.result.held();
    ++r.outcomes[static_cast<std::size_t>(record.result.outcome)];
  }
}

std::uint64_t input_grasps(const fs::path& input) {
  try {
    return h5::dims(h5::File::open_read(input).root(), "grasps/transforms").at(0);
  } catch (const Error&) {
    return 0;  // read_acronym_input() says what is wrong, when the file is relabeled
  }
}

}  // namespace

RelabelSummary relabel_acronym(const LabelConfig& config, const RelabelOptions& options) {
  validate_config(config);
  const std::vector<fs::path> all = list_acronym_files(options.acronym_dir);
  std::error_code ec;
  if (fs::exists(options.out_dir, ec) && fs::equivalent(options.out_dir, options.acronym_dir, ec))
    fail("out_dir", "{} is the folder of the ACRONYM files: the outputs would replace their inputs",
         options.out_dir.string());
  JobOptions job_options;
  job_options.dir = options.out_dir;
  job_options.what = "graspflow label --acronym";
  job_options.task_index = options.task_index;
  job_options.task_count = options.task_count;
  job_options.item_count = all.size();
  job_options.items =
      fmt::format("the {} ACRONYM files of {}", all.size(), options.acronym_dir.string());
  job_options.item_name = [&](std::size_t k) { return all[k].filename().string(); };
  job_options.progress_label = "relabel";
  job_options.progress = options.progress;
  ResumableJob job(std::move(job_options));
  const std::string config_yaml = config_to_yaml(config);
  auto output_of = [&](std::size_t k) { return options.out_dir / all[k].filename(); };

  std::map<std::size_t, RelabelFileResult> relabeled;
  RelabelSummary summary;
  JobSteps steps;
  steps.check = [&](std::size_t k) {
    const fs::path output = output_of(k);
    const std::string problem =
        relabel_output_problem(all[k], output, options.meshes_dir, config_yaml);
    if (problem.empty()) return ItemState::complete();
    if (!fs::exists(output)) return ItemState::to_do();
    if (!written_by_relabel(output))
      return ItemState::refused(fmt::format(
          "{}: exists and was not written by graspflow label --acronym; refusing to overwrite it "
          "(move it away or choose another --out)",
          output.string()));
    return ItemState::to_do(problem);
  };
  steps.work = [&](std::size_t k) { return input_grasps(all[k]); };
  steps.run = [&](std::size_t k, const std::string& redo, Progress& progress) {
    RelabelFileResult& r = relabeled[k];
    r.file = all[k].filename().string();
    const auto file_start = std::chrono::steady_clock::now();
    try {
      relabel_file(all[k], output_of(k), config, config_yaml, options, progress, r);
      r.reason = redo.empty() ? "" : "redone: " + redo;
      summary.grasps_labeled += r.grasps;
    } catch (const Error& e) {
      r.status = RelabelStatus::kFailed;
      r.reason = e.what();
    }
    r.seconds = seconds_since(file_start);
  };
  const JobOutcome outcome = job.run(steps);

  for (const JobOutcome::Item& item : outcome.items) {
    RelabelFileResult r;
    if (item.state.kind == ItemState::kToDo) r = relabeled.at(item.index);
    r.file = all[item.index].filename().string();
    if (item.state.kind == ItemState::kRefused) r.reason = item.state.reason;
    if (item.state.kind == ItemState::kComplete) {
      r.status = RelabelStatus::kComplete;
      try {
        r.grasps = input_grasps(output_of(item.index));
        r.held = held_in_output(output_of(item.index));
      } catch (const Error& e) {
        r.status = RelabelStatus::kFailed;
        r.reason = e.what();
      }
    }
    summary.files.push_back(std::move(r));
  }
  summary.wall_s = job.elapsed_s();
  summary.report = relabel_report_path(options.out_dir, options.task_index, options.task_count);
  job.write_report(summary.report.filename().string(),
                   format_relabel_report_json(summary, options, config));
  return summary;
}

std::string format_relabel_report_json(const RelabelSummary& summary, const RelabelOptions& options,
                                       const LabelConfig& config) {
  json files = json::array();
  for (const RelabelFileResult& r : summary.files) {
    json outcomes = json::object();
    for (int i = 0; i < kOutcomeCount; ++i)
      outcomes[outcome_name(static_cast<Outcome>(i))] = r.outcomes[static_cast<std::size_t>(i)];
    files.push_back({
        {"file", r.file},
        {"status", relabel_status_name(r.status)},
        {"reason", r.reason.empty() ? json(nullptr) : json(r.reason)},
        {"mesh", r.mesh.empty() ? json(nullptr) : json(r.mesh)},
        {"grasps", r.grasps},
        {"held", r.held},
        {"held_share", r.grasps > 0 && r.status != RelabelStatus::kFailed
                           ? json(static_cast<double>(r.held) / static_cast<double>(r.grasps))
                           : json(nullptr)},
        {"outcomes", r.status == RelabelStatus::kRelabeled ? outcomes : json(nullptr)},
        {"seconds", r.seconds},
    });
  }
  const json report{
      {"schema", kRelabelReportSchema},
      {"schema_version", kRelabelReportSchemaVersion},
      {"acronym_dir", options.acronym_dir.string()},
      {"meshes_dir", options.meshes_dir.string()},
      {"out_dir", options.out_dir.string()},
      {"task_index", options.task_index},
      {"task_count", options.task_count},
      {"threads", options.threads},
      {"replace_quality", options.replace_quality},
      {"config", config_to_yaml(config)},
      {"seed", config.seed},
      {"graspflow_version", project_version()},
      {"mujoco_version", mujoco_version()},
      {"files", files},
      {"totals",
       {{"files", summary.files.size()},
        {"relabeled", summary.count(RelabelStatus::kRelabeled)},
        {"complete", summary.count(RelabelStatus::kComplete)},
        {"failed", summary.count(RelabelStatus::kFailed)},
        {"grasps_labeled", summary.grasps_labeled},
        {"wall_s", summary.wall_s},
        {"grasps_per_s",
         summary.wall_s > 0 ? json(summary.grasps_labeled / summary.wall_s) : json(nullptr)}}},
  };
  return report.dump(2) + "\n";
}

}  // namespace graspflow::dataset
