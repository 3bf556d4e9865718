#include "graspflow/dataset/acronym.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/version.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/dataset/grasp_fields.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/object_io.h"

namespace graspflow::dataset {

using sim::GraspRecord;

namespace {

// One object's ACRONYM file at `path`.
void write_acronym_file(const std::filesystem::path& path, const objects::ObjectModel& object,
                        const std::vector<GraspRecord>& records,
                        const std::filesystem::path& objects_dir, int protocol) {
  h5::File file = h5::File::create(path);
  const h5::Location root = file.root();
  // The poses and ACRONYM's qualities, as the field table names and types them.
  const h5::WriteOptions options;  // ACRONYM's layout: whole-array defaults
  write_grasp_fields(h5::group(root, "grasps"), FieldGroup::kAcronymGrasps, records, options);
  write_grasp_fields(h5::group(root, "grasps/qualities/flex"), FieldGroup::kAcronymQualities,
                     records, options);
  const h5::Location gripper = h5::group(root, "gripper");
  h5::write_string(gripper, "type", "panda");
  const std::vector<double> configuration{grasp_frame::kMaxFingerOpening};
  h5::write<double>(gripper, "configuration", configuration, {1});
  const h5::Location obj = h5::group(root, "object");
  h5::write_string(obj, "file", (objects_dir / (object.name + ".obj")).string());
  auto scalar = [&](const char* key, double value) {
    h5::write<double>(obj, key, std::span<const double>(&value, 1), {});
  };
  // /object/file is the object set's .obj, already in metres (an imported mesh was scaled
  // by object.scale when it was imported): ACRONYM's readers multiply the file by this.
  scalar("scale", 1.0);
  scalar("density", object.density_kg_m3);
  scalar("friction", object.friction);
  scalar("mass", object.mass.mass_kg);
  scalar("volume", object.mass.volume_m3);
  h5::write<double>(obj, "com", std::span<const double>(object.mass.com.data(), 3), {3});
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> inertia = object.mass.inertia_about_com;
  h5::write<double>(obj, "inertia", std::span<const double>(inertia.data(), 9), {3, 3});
  h5::set_attr(root, "simulator",
               fmt::format("graspflow {} shake test in MuJoCo {} (not FleX)", project_version(),
                           mujoco_version()));
  h5::set_attr(root, "label_protocol", std::int64_t{protocol});
  file.close();
}

}  // namespace

AcronymExportSummary export_acronym(const std::filesystem::path& shards_dir,
                                    const std::filesystem::path& objects_dir,
                                    const std::filesystem::path& out_dir) {
  const std::vector<std::filesystem::path> shards = list_shards(shards_dir);

  const std::vector<objects::ObjectModel> objects = objects::read_object_set(objects_dir);
  std::map<std::string, const objects::ObjectModel*> by_name;
  for (const auto& o : objects) by_name[o.name] = &o;
  require_writable_dir(out_dir, true);

  // Streamed: one shard and one object's records in memory. A dataset's rows come object by
  // object, so an object's file is written (under a temporary name) once the next object's rows
  // begin; every file is renamed into place at the end, so a failure leaves none.
  std::vector<std::unique_ptr<AtomicOutput>> written;
  std::set<std::string> done;
  std::string name;  // the current object
  std::vector<GraspRecord> records;
  std::optional<int> protocol;  // the shards' label protocol: one for all
  AcronymExportSummary summary;
  auto finish_object = [&] {
    if (records.empty()) return;
    auto& out = written.emplace_back(std::make_unique<AtomicOutput>(out_dir / (name + ".h5")));
    write_acronym_file(out->temp_path(), *by_name[name], records, objects_dir, *protocol);
    done.insert(name);
    ++summary.files;
    summary.grasps += records.size();
    records.clear();
  };
  for (const auto& path : shards) {
    ShardContents contents = read_shard(path);
    if (protocol && *protocol != contents.label_protocol)
      fail(path.string(), "was labeled under label protocol {}, {} under protocol {}",
           contents.label_protocol, shards.front().filename().string(), *protocol);
    protocol = contents.label_protocol;
    for (GraspRecord& r : contents.records) {
      const auto& object = contents.object_names.at(static_cast<std::size_t>(r.object_index));
      if (object != name) {
        finish_object();
        if (!by_name.contains(object))
          fail(path.string(), "object '{}' is not in the object set {}", object,
               objects_dir.string());
        if (done.contains(object))
          fail(path.string(),
               "object '{}' has grasps here after other objects' grasps: the export needs each "
               "object's grasps together, in shard order, as graspflow label writes them",
               object);
        name = object;
      }
      records.push_back(std::move(r));
    }
  }
  finish_object();
  for (auto& out : written) out->commit();
  return summary;
}

}  // namespace graspflow::dataset
