#include "graspflow/dataset/trial_trace.h"

#include <mujoco/mujoco.h>

#include <algorithm>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/dataset/grasp_fields.h"
#include "graspflow/dataset/provenance.h"
#include "graspflow/dataset/shard.h"

namespace graspflow::dataset {

using sim::GraspRecord;
using sim::kTrialPhaseNames;
using sim::TrialPhase;
using sim::World;
using sim::WorldData;
namespace {

std::string geom_name(const mjModel* m, int geom) {
  const char* name = mj_id2name(m, mjOBJ_GEOM, geom);
  return name ? name : fmt::format("geom_{}", geom);
}

// Row-major 4x4 matrices, one per pose.
std::vector<double> matrices(const std::vector<Pose>& poses) {
  std::vector<double> out;
  out.reserve(16 * poses.size());
  for (const Pose& X : poses)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) out.push_back(X.matrix()(r, c));
  return out;
}

}  // namespace

double TrialTrace::max_penetration_m() const {
  double most = 0;
  for (const TraceContact& c : contacts) most = std::max(most, c.penetration_m);
  return most;
}

int TrialTrace::last_step_of(TrialPhase p) const {
  for (int s = static_cast<int>(steps()) - 1; s >= 0; --s)
    if (phase[static_cast<std::size_t>(s)] == static_cast<std::int8_t>(p)) return s;
  return -1;
}

void TrialRecorder::on_step(const WorldData& data, TrialPhase phase, int motion) {
  const World& world = data.world();
  const mjModel* m = world.model();
  const mjData* d = data.data();
  TrialTrace& t = trace_;
  const auto step = static_cast<std::int32_t>(t.steps());
  t.time_s.push_back(d->time);
  t.phase.push_back(static_cast<std::int8_t>(phase));
  t.motion.push_back(motion);
  std::array<double, 2> opening{}, force{}, pad{};
  for (int f = 0; f < 2; ++f) {
    opening[f] = d->qpos[world.finger_qpos[f]];
    force[f] = d->actuator_force[world.finger_actuator[f]];
    data.pad_touches_object(f, &pad[f]);
  }
  t.finger_opening_m.push_back(opening);
  t.finger_force_n.push_back(force);
  t.pad_normal_force_n.push_back(pad);
  t.X_WG.push_back(data.hand_pose());
  t.X_WO.push_back(data.object_pose());
  const int first = world.object_first_geom, last = first + world.object_geom_count;
  std::int32_t count = 0;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& contact = d->contact[i];
    const bool object1 = contact.geom1 >= first && contact.geom1 < last;
    const bool object2 = contact.geom2 >= first && contact.geom2 < last;
    if (object1 == object2) continue;  // only hand-object contacts exist; be safe anyway
    TraceContact c;
    c.step = step;
    c.geom1 = contact.geom1;
    c.geom2 = contact.geom2;
    c.hand_geom = geom_name(m, object1 ? contact.geom2 : contact.geom1);
    // The object's geoms are its convex parts, in order (world_mjcf).
    const int geom = object1 ? contact.geom1 : contact.geom2;
    const auto part = static_cast<std::size_t>(geom - first);
    const auto& parts = world.object().parts;
    c.object_part = part < parts.size() ? parts[part].name : geom_name(m, geom);
    c.object_label = part < parts.size() ? parts[part].label : "";
    c.penetration_m = -contact.dist;
    mjtNum wrench[6];
    mj_contactForce(m, d, i, wrench);
    c.normal_force_n = wrench[0];
    c.normal = Vec3(contact.frame[0], contact.frame[1], contact.frame[2]);
    c.position_m = Vec3(contact.pos[0], contact.pos[1], contact.pos[2]);
    t.contacts.push_back(std::move(c));
    ++count;
  }
  t.contact_count.push_back(count);
}

void write_trial_trace(const std::filesystem::path& path, const TrialTrace& t,
                       const TraceMetadata& meta) {
  const hsize_t n = t.steps(), k = t.contacts.size();
  AtomicOutput out(path);
  {
    h5::File file = h5::File::create(out.temp_path());
    const h5::Location root = file.root();
    const h5::WriteOptions options{.chunk_rows = 4096, .deflate_level = 4};
    const h5::Location steps = h5::group(root, "steps");
    auto pairs = [&](const char* name, const std::vector<std::array<double, 2>>& rows) {
      std::vector<double> flat;
      for (const auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
      h5::write<double>(steps, name, flat, {n, 2}, options);
    };
    h5::write<double>(steps, "time_s", t.time_s, {n}, options);
    h5::write<std::int8_t>(steps, "phase", t.phase, {n}, options);
    h5::write<std::int32_t>(steps, "motion", t.motion, {n}, options);
    pairs("finger_opening_m", t.finger_opening_m);
    pairs("finger_force_n", t.finger_force_n);
    pairs("pad_normal_force_n", t.pad_normal_force_n);
    std::vector<double> width;
    for (std::size_t s = 0; s < n; ++s) width.push_back(t.finger_width_m(s));
    h5::write<double>(steps, "finger_width_m", width, {n}, options);
    std::vector<Pose> X_GO;
    for (std::size_t s = 0; s < n; ++s) X_GO.push_back(t.X_GO(s));
    h5::write<double>(steps, "X_WG", matrices(t.X_WG), {n, 4, 4}, options);
    h5::write<double>(steps, "X_WO", matrices(t.X_WO), {n, 4, 4}, options);
    h5::write<double>(steps, "X_GO", matrices(X_GO), {n, 4, 4}, options);
    h5::write<std::int32_t>(steps, "contact_count", t.contact_count, {n}, options);

    const h5::Location contacts = h5::group(root, "contacts");
    std::vector<std::int32_t> step, geom;
    std::vector<double> penetration, force, normal, position;
    std::vector<std::string> hand, part, label;
    for (const TraceContact& c : t.contacts) {
      step.push_back(c.step);
      geom.insert(geom.end(), {c.geom1, c.geom2});
      hand.push_back(c.hand_geom);
      part.push_back(c.object_part);
      label.push_back(c.object_label);
      penetration.push_back(c.penetration_m);
      force.push_back(c.normal_force_n);
      normal.insert(normal.end(), c.normal.data(), c.normal.data() + 3);
      position.insert(position.end(), c.position_m.data(), c.position_m.data() + 3);
    }
    h5::write<std::int32_t>(contacts, "step", step, {k}, options);
    h5::write<std::int32_t>(contacts, "geom", geom, {k, 2}, options);
    h5::write_strings(contacts, "hand_geom", hand);
    h5::write_strings(contacts, "object_part", part);
    h5::write_strings(contacts, "object_label", label);
    h5::write<double>(contacts, "penetration_m", penetration, {k}, options);
    h5::write<double>(contacts, "normal_force_n", force, {k}, options);
    h5::write<double>(contacts, "normal", normal, {k, 3}, options);
    h5::write<double>(contacts, "position_m", position, {k, 3}, options);

    h5::stamp_schema(root, kTraceSchema);
    write_label_protocol(root);
    // The grasp's fields as the field table places them in traces: X_OG, grasp_index, outcome
    // (its name) and outcome_code, ACRONYM's four motions, final_width.
    GraspRecord grasp;
    grasp.X_OG = meta.X_OG;
    grasp.grasp_index = meta.grasp_index;
    grasp.result = meta.result;
    write_trace_fields(root, grasp);
    h5::set_attr(root, "object_name", meta.object_name);
    std::string motions;
    for (const std::string& name : meta.motions) motions += (motions.empty() ? "" : ",") + name;
    h5::set_attr(root, "motion_names", motions);
    h5::set_attr(root, "phase_names", kTrialPhaseNames.joined());
    h5::set_attr(root, "config", meta.config_yaml);
    h5::set_attr(root, "seed", static_cast<std::int64_t>(meta.seed));
    write_version_attributes(root);
    file.close();
  }
  out.commit();
}

}  // namespace graspflow::dataset
