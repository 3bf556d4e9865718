#include "graspflow/sim/world.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>

#include "convex_collision.h"
#include "graspflow/core/error.h"
#include "graspflow/core/version.h"

namespace graspflow::sim {
namespace {

// MuJoCo's default warning handler prints; graspflow records trouble as a grasp outcome
// (sim_unstable) from mjData's warning counters instead, so warnings are silenced.
void ignore_warning(const char*) {}

int require_id(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) fail("World", "panda_hand.xml has no element named '{}'", name);
  return id;
}

// Sum of the warnings that mean the step went wrong.
int trouble_count(const mjData* d) {
  return d->warning[mjWARN_BADQACC].number + d->warning[mjWARN_BADQPOS].number +
         d->warning[mjWARN_BADQVEL].number + d->warning[mjWARN_BADCTRL].number +
         d->warning[mjWARN_CONTACTFULL].number + d->warning[mjWARN_CNSTRFULL].number +
         d->warning[mjWARN_INERTIA].number;
}

void write_pose_qpos(mjtNum* qpos, const Pose& X) {
  const Eigen::Quaterniond q(X.linear());
  qpos[0] = X.translation().x();
  qpos[1] = X.translation().y();
  qpos[2] = X.translation().z();
  qpos[3] = q.w();
  qpos[4] = q.x();
  qpos[5] = q.y();
  qpos[6] = q.z();
}

Pose body_pose(const mjData* d, int body) {
  Pose X = Pose::Identity();
  X.translation() = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * body);
  X.linear() = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * body);
  return X;
}

}  // namespace

// mj_loadXML uses process-wide state (error callbacks, parser): compile one model at a time.
std::mutex& mujoco_compile_mutex() {
  static std::mutex mutex;
  return mutex;
}

namespace {

// Outputs record the MuJoCo graspflow was built with (core/version.h): the one that runs must be
// it.
void check_mujoco_library() {
  static const bool checked = [] {
    if (mj_version() != mjVERSION_HEADER || mujoco_version() != mj_versionString())
      fail("MuJoCo", "the library loaded is {} (header {}), graspflow was built with {}",
           mj_versionString(), mjVERSION_HEADER, mujoco_version());
    return true;
  }();
  (void)checked;
}

}  // namespace

std::string world_mjcf(const objects::ObjectModel& object, const WorldConfig& config) {
  const PhysicsConfig& physics = config.physics;
  std::string xml = panda_hand_mjcf();
  const std::string option = fmt::format(
      "\n  <option timestep=\"{}\" cone=\"{}\" impratio=\"{}\" solver=\"Newton\" "
      "iterations=\"{}\" noslip_iterations=\"{}\" gravity=\"{} {} {}\">\n"
      "    <flag multiccd=\"{}\"/>\n  </option>\n"
      "  <size nconmax=\"100\" njmax=\"500\"/>\n",
      physics.timestep_s, physics.cone, physics.impratio, physics.solver_iterations,
      physics.noslip_iterations, physics.gravity_m_s2[0], physics.gravity_m_s2[1],
      physics.gravity_m_s2[2], physics.multi_point_contacts ? "enable" : "disable");
  const std::size_t root = xml.find("<mujoco");
  xml.insert(xml.find('>', root) + 1, option);

  std::ostringstream assets, body;
  assets << "\n  <asset>\n";
  // The body's frame B sits at the centre of mass (axes of O): a free body whose origin lies
  // far from its mass (a ShapeNet mesh keeps its modelling origin, metres away) is integrated
  // badly, since MuJoCo moves the origin along a straight line per step while the body turns
  // about its centre of mass, and the contacts then push back the error. Vertices are in B.
  body << "    <body name=\"object\">\n      <freejoint name=\"object_free\"/>\n";
  const objects::MassProperties& mass = object.mass;
  const Mat3& I = mass.inertia_about_com;
  body << fmt::format(
      "      <inertial pos=\"0 0 0\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>\n",
      mass.mass_kg, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
  for (std::size_t p = 0; p < object.parts.size(); ++p) {
    assets << fmt::format("    <mesh name=\"object_part_{}\" vertex=\"", p);
    for (const Vec3& v : object.parts[p].hull.vertices) {
      const Vec3 v_B = v - mass.com;
      assets << fmt::format("{:.9g} {:.9g} {:.9g} ", v_B.x(), v_B.y(), v_B.z());
    }
    assets << "\"/>\n";
    // priority 1: hand-object contacts take the object's friction and softness.
    body << fmt::format(
        "      <geom name=\"object_part_{0}\" type=\"mesh\" mesh=\"object_part_{0}\" "
        "contype=\"0\" conaffinity=\"1\" condim=\"4\" priority=\"1\" friction=\"{1} {2} {3}\" "
        "solref=\"{4} 1\" rgba=\"0.85 0.35 0.2 1\" group=\"0\"/>\n",
        p, object.friction, physics.torsional_friction_m, physics.rolling_friction_m,
        physics.contact_timeconst_s);
  }
  assets << "  </asset>\n";
  body << "    </body>\n  ";
  xml.insert(xml.find("</worldbody>"), body.str());
  xml.insert(xml.find("<worldbody>"), assets.str() + "  ");
  return xml;
}

World::World(const objects::ObjectModel& object, const WorldConfig& config)
    : object_(object), config_(config) {
  check_mujoco_library();
  validate_config(config_);
  const auto& solimp = config_.physics.contact_solimp;
  if (!(solimp[0] > 0 && solimp[0] < 1 && solimp[1] > 0 && solimp[1] < 1 && solimp[2] > 0 &&
        solimp[3] > 0 && solimp[3] < 1 && solimp[4] >= 1))
    fail("world.physics.contact_solimp",
         "must be [dmin, dmax, width, midpoint, power] with dmin, dmax, midpoint in (0, 1), "
         "width > 0 (m), power >= 1; got [{}]",
         fmt::join(solimp, ", "));
  if (object_.parts.empty()) fail("World", "object '{}' has no convex parts", object_.name);
  if (!(object_.mass.mass_kg > 0))
    fail("World", "object '{}' has no mass (mass properties not computed?)", object_.name);
  const std::string xml = world_mjcf(object_, config_);
  {
    std::lock_guard lock(mujoco_compile_mutex());
    mju_user_warning = ignore_warning;
    install_box_mesh_collision();
    auto vfs = std::make_unique<mjVFS>();  // ~2 MB: keep it off the stack
    mj_defaultVFS(vfs.get());
    const char* name = "graspflow_world.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
      fail("World", "cannot allocate MuJoCo's virtual file for '{}'", object_.name);
    const int file = mj_findFileVFS(vfs.get(), name);
    std::memcpy(vfs->filedata[file], xml.data(), xml.size());
    char error[1024] = "";
    model_ = mj_loadXML(name, vfs.get(), error, sizeof(error));
    mj_deleteVFS(vfs.get());
    if (!model_) fail("World", "MuJoCo rejected the model of object '{}': {}", object_.name, error);
  }

  hand_body = require_id(model_, mjOBJ_BODY, "hand");
  object_body = require_id(model_, mjOBJ_BODY, "object");
  mocap_index = model_->body_mocapid[require_id(model_, mjOBJ_BODY, "hand_target")];
  const char* fingers[2] = {"left_finger", "right_finger"};
  const char* pads[2] = {"left_pad", "right_pad"};
  for (int i = 0; i < 2; ++i) {
    const int joint = require_id(model_, mjOBJ_JOINT, fingers[i]);
    finger_qpos[i] = model_->jnt_qposadr[joint];
    finger_dof[i] = model_->jnt_dofadr[joint];
    finger_actuator[i] = require_id(model_, mjOBJ_ACTUATOR, fingers[i]);
    pad_geom[i] = require_id(model_, mjOBJ_GEOM, pads[i]);
    finger_body[i] = require_id(model_, mjOBJ_BODY, fingers[i]);
  }
  const int hand_joint = require_id(model_, mjOBJ_JOINT, "hand_free");
  const int object_joint = require_id(model_, mjOBJ_JOINT, "object_free");
  hand_qpos = model_->jnt_qposadr[hand_joint];
  object_qpos = model_->jnt_qposadr[object_joint];
  hand_dof = model_->jnt_dofadr[hand_joint];
  object_dof = model_->jnt_dofadr[object_joint];
  object_first_geom = model_->body_geomadr[object_body];
  object_geom_count = model_->body_geomnum[object_body];

  // The drive and contact parameters come from the config, not from the asset.
  const HandConfig& hand = config_.hand;
  for (int i = 0; i < 2; ++i) {
    const int a = finger_actuator[i];
    model_->actuator_gainprm[a * mjNGAIN] = hand.finger_gain_n_per_m;
    model_->actuator_biasprm[a * mjNBIAS + 1] = -hand.finger_gain_n_per_m;
    model_->actuator_biasprm[a * mjNBIAS + 2] = -hand.finger_damping_ns_per_m;
    model_->actuator_forcerange[2 * a] = -hand.grip_force_n;
    model_->actuator_forcerange[2 * a + 1] = hand.grip_force_n;
    model_->dof_damping[finger_dof[i]] = 0;
    model_->dof_armature[finger_dof[i]] = hand.finger_drive_inertia_kg;
  }
  const double mass_scale = hand.hand_mass_kg / model_->body_mass[hand_body];
  model_->body_mass[hand_body] *= mass_scale;
  for (int k = 0; k < 3; ++k) model_->body_inertia[3 * hand_body + k] *= mass_scale;
  for (int g = 0; g < model_->ngeom; ++g) {
    model_->geom_solref[mjNREF * g] = config_.physics.contact_timeconst_s;
    model_->geom_margin[g] = config_.physics.contact_margin_m;
    for (int k = 0; k < mjNIMP; ++k)
      model_->geom_solimp[mjNIMP * g + k] = config_.physics.contact_solimp[k];
  }
  // Every equality (the hand's weld, the fingers' coupling) as stiff as the contacts.
  for (int e = 0; e < model_->neq; ++e)
    model_->eq_solref[mjNREF * e] = config_.physics.contact_timeconst_s;
  mjData* scratch = mj_makeData(model_);
  mj_setConst(model_, scratch);  // refresh constants derived from masses
  mj_deleteData(scratch);
  register_model_meshes(model_);
}

World::~World() {
  unregister_model_meshes(model_);
  mj_deleteModel(model_);
}

WorldData::WorldData(const World& world) : world_(world), data_(mj_makeData(world.model())) {
  if (!data_) fail("WorldData", "MuJoCo could not allocate data for '{}'", world.object().name);
}

WorldData::~WorldData() { mj_deleteData(data_); }

void WorldData::reset(const Pose& X_WG, double finger_opening_m) {
  const mjModel* m = model();
  mj_resetData(m, data_);
  write_pose_qpos(data_->qpos + world_.hand_qpos, X_WG);
  set_object_pose(Pose::Identity());
  for (int i = 0; i < 2; ++i) data_->qpos[world_.finger_qpos[i]] = finger_opening_m;
  command_finger_opening(finger_opening_m);
  set_hand_target(X_WG);
  mj_forward(m, data_);
}

void WorldData::command_finger_opening(double opening_m) {
  closing_ = false;
  for (int i = 0; i < 2; ++i) data_->ctrl[world_.finger_actuator[i]] = opening_m;
}

void WorldData::command_close() {
  closing_ = true;
  squeezing_ = false;
  for (int i = 0; i < 2; ++i)
    data_->ctrl[world_.finger_actuator[i]] = data_->qpos[world_.finger_qpos[i]];
}

void WorldData::update_close_command() {
  const mjModel* m = world_.model();
  // As Franka's grasp: the fingers move at the closing speed until both are on the object,
  // then squeeze with the grip force. Squeezing on first touch would throw a light object at
  // the other finger with the full force.
  // The finger joints are coupled (the asset's finger_coupling), and both servos stay, given the
  // same commands: on the coupled pair they act as one drive of twice the stiffness and force.
  // So the pair closes at the closing speed, a free object that one finger reaches first is
  // pushed along until the other touches it, and squeezed between them it takes
  // (F_left + F_right) / 2 = the grip force from each (the coupling carries the difference).
  // One servo per finger also keeps each finger's force limit and the traces' per-finger forces.
  if (!squeezing_ && finger_touches_object(0) && finger_touches_object(1)) {
    squeezing_ = true;
    squeeze_start_s_ = data_->time;
  }
  const HandConfig& hand = world_.config().hand;
  const double step_m = hand.closing_speed_m_s * m->opt.timestep;
  const double squeezed_s = data_->time + m->opt.timestep - squeeze_start_s_;  // by step's end
  const double squeeze_rise =
      hand.squeeze_ramp_time_s > 0 ? std::min(1.0, squeezed_s / hand.squeeze_ramp_time_s) : 1.0;
  for (int i = 0; i < 2; ++i) {
    const int a = world_.finger_actuator[i];
    if (!squeezing_) {
      const double past_closed = m->actuator_ctrlrange[2 * a];
      data_->ctrl[a] = std::max(past_closed, data_->ctrl[a] - step_m);
    } else {
      // The servo's set point sits force/gain past the finger, so it pushes with `force`: the
      // grip force once ramped up, less as the finger speeds up (a motor's force-speed line).
      const double closing_speed = -data_->qvel[world_.finger_dof[i]];
      const double force =
          hand.grip_force_n * squeeze_rise *
          std::clamp(1.0 - closing_speed / hand.squeeze_no_load_speed_m_s, 0.0, 1.0);
      data_->ctrl[a] = data_->qpos[world_.finger_qpos[i]] - force / hand.finger_gain_n_per_m;
    }
  }
}

void WorldData::set_hand_target(const Pose& X_WG) {
  const int k = world_.mocap_index;
  const Eigen::Quaterniond q(X_WG.linear());
  for (int i = 0; i < 3; ++i) data_->mocap_pos[3 * k + i] = X_WG.translation()[i];
  data_->mocap_quat[4 * k] = q.w();
  data_->mocap_quat[4 * k + 1] = q.x();
  data_->mocap_quat[4 * k + 2] = q.y();
  data_->mocap_quat[4 * k + 3] = q.z();
}

bool WorldData::step() {
  if (closing_) update_close_command();
  const int before = trouble_count(data_);
  mj_step(model(), data_);
  if (trouble_count(data_) != before) return false;
  for (int i = 0; i < world_.model()->nq; ++i)
    if (!std::isfinite(data_->qpos[i])) return false;
  return true;
}

Pose WorldData::hand_pose() const { return body_pose(data_, world_.hand_body); }
Pose WorldData::object_pose() const {
  Pose X_WO = body_pose(data_, world_.object_body);
  X_WO.translation() -= X_WO.linear() * world_.object().mass.com;
  return X_WO;
}

void WorldData::set_object_pose(const Pose& X_WO) {
  Pose X_WB = X_WO;
  X_WB.translation() += X_WO.linear() * world_.object().mass.com;
  write_pose_qpos(data_->qpos + world_.object_qpos, X_WB);
}

double WorldData::finger_width() const {
  return data_->qpos[world_.finger_qpos[0]] + data_->qpos[world_.finger_qpos[1]];
}

double WorldData::finger_speed() const {
  return std::max(std::abs(data_->qvel[world_.finger_dof[0]]),
                  std::abs(data_->qvel[world_.finger_dof[1]]));
}

bool WorldData::pad_touches_object(int pad, double* normal_force_n) const {
  const int pad_geom = world_.pad_geom[pad];
  const int first = world_.object_first_geom, last = first + world_.object_geom_count;
  bool touches = false;
  double force = 0;
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& contact = data_->contact[c];
    const int other = contact.geom1 == pad_geom   ? contact.geom2
                      : contact.geom2 == pad_geom ? contact.geom1
                                                  : -1;
    if (other < first || other >= last) continue;
    touches = true;
    if (normal_force_n) {
      mjtNum wrench[6];
      mj_contactForce(model(), data_, c, wrench);
      force += wrench[0];
    }
  }
  if (normal_force_n) *normal_force_n = force;
  return touches;
}

bool WorldData::finger_touches_object(int finger) const {
  const mjModel* m = world_.model();
  const int body = world_.finger_body[finger];
  const int first = world_.object_first_geom, last = first + world_.object_geom_count;
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& contact = data_->contact[c];
    const bool finger1 = m->geom_bodyid[contact.geom1] == body;
    const int other = finger1                                 ? contact.geom2
                      : m->geom_bodyid[contact.geom2] == body ? contact.geom1
                                                              : -1;
    if (other >= first && other < last) return true;
  }
  return false;
}

void WorldData::ModelDeleter::operator()(mjModel* m) const {
  unregister_model_meshes(m);
  mj_deleteModel(m);
}

const mjModel* WorldData::model() const { return perturbed_ ? own_model_.get() : world_.model(); }

void WorldData::set_object_perturbation(const Vec3& com_offset_O, double friction_scale) {
  if (com_offset_O.isZero(0) && friction_scale == 1) {
    perturbed_ = false;
    return;
  }
  const mjModel* base = world_.model();
  if (!own_model_) {
    own_model_.reset(mj_copyModel(nullptr, base));
    if (!own_model_)
      fail("WorldData", "MuJoCo could not copy the model of '{}'", world_.object().name);
    register_model_meshes(own_model_.get());  // the box-mesh contacts' per-mesh data
  }
  mjModel* m = own_model_.get();
  const int b = world_.object_body;
  for (int k = 0; k < 3; ++k)
    m->body_ipos[3 * b + k] = base->body_ipos[3 * b + k] + com_offset_O[k];
  // The compiler's shortcuts for a centre of mass at the body frame no longer hold: the inertial
  // frame is not the body frame (a geom placed "as the inertial frame" keeps its own pose) and
  // the body's block of the mass matrix is not diagonal.
  const bool moved = !com_offset_O.isZero(0);
  m->body_sameframe[b] = moved ? 0 : base->body_sameframe[b];
  m->body_simple[b] = moved ? 0 : base->body_simple[b];
  const int first_dof = m->body_dofadr[b], last_dof = first_dof + m->body_dofnum[b];
  for (int i = 0; i < m->nv; ++i) {
    m->dof_simplenum[i] = base->dof_simplenum[i];
    if (moved && i < last_dof)  // no run of simple dofs reaches into the object's
      m->dof_simplenum[i] = std::min(m->dof_simplenum[i], std::max(0, first_dof - i));
  }
  for (int g = world_.object_first_geom; g < world_.object_first_geom + world_.object_geom_count;
       ++g) {
    for (int k = 0; k < 3; ++k)
      m->geom_friction[3 * g + k] = base->geom_friction[3 * g + k] * friction_scale;
    m->geom_sameframe[g] = moved && base->geom_sameframe[g] == 2 ? 0 : base->geom_sameframe[g];
  }
  // The constants derived from the mass distribution (inverse weights at qpos0, mean inertia),
  // as compiling the model with this centre of mass gives them; from a reset state, so they do
  // not depend on the previous trial.
  mj_resetData(m, data_);
  mj_setConst(m, data_);
  perturbed_ = true;
}

}  // namespace graspflow::sim
