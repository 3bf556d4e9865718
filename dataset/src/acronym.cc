#include "graspflow/dataset/acronym.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <optional>
#include <regex>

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

AcronymExportSummary export_acronym(const std::filesystem::path& shards_dir,
                                    const std::filesystem::path& objects_dir,
                                    const std::filesystem::path& out_dir) {
  const std::vector<std::filesystem::path> shards = list_shards(shards_dir);

  const std::vector<objects::ObjectModel> objects = objects::read_object_set(objects_dir);
  std::map<std::string, const objects::ObjectModel*> by_name;
  for (const auto& o : objects) by_name[o.name] = &o;

  // Group every record by object name, in shard order.
  std::map<std::string, std::vector<GraspRecord>> grasps;
  std::optional<int> protocol;  // the shards' label protocol: one for all
  for (const auto& path : shards) {
    ShardContents contents = read_shard(path);
    if (protocol && *protocol != contents.label_protocol)
      fail(path.string(), "was labeled under label protocol {}, {} under protocol {}",
           contents.label_protocol, shards.front().filename().string(), *protocol);
    protocol = contents.label_protocol;
    for (GraspRecord& r : contents.records) {
      const auto& name = contents.object_names.at(static_cast<std::size_t>(r.object_index));
      if (!by_name.contains(name))
        fail(path.string(), "object '{}' is not in the object set {}", name, objects_dir.string());
      grasps[name].push_back(r);
    }
  }
  require_writable_dir(out_dir, true);
  AcronymExportSummary summary;
  for (const auto& [name, records] : grasps) {
    const objects::ObjectModel& object = *by_name[name];
    AtomicOutput out(out_dir / (name + ".h5"));
    {
      h5::File file = h5::File::create(out.temp_path());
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
      h5::write_string(obj, "file", (objects_dir / (name + ".obj")).string());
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
      h5::set_attr(root, "label_protocol", std::int64_t{*protocol});
      file.close();
    }
    out.commit();
    ++summary.files;
    summary.grasps += records.size();
  }
  return summary;
}

}  // namespace graspflow::dataset
