// The simulated world: the free-floating Panda hand (assets/panda_hand.xml) and one free object,
// compiled once into a read-only World (mjModel), simulated through per-worker WorldData (mjData),
// as MuJoCo and Pinocchio split Model and Data.
//
// World frame W = the object frame O at the start of a trial: the object is placed at the origin
// with identity rotation, so a grasp pose X_OG is also the hand's initial pose in W.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <mutex>
#include <string>

#include "graspflow/core/config.h"
#include "graspflow/core/pose.h"
#include "graspflow/objects/object.h"

namespace graspflow::sim {

// MuJoCo solver and contact settings. Defaults follow REFERENCE.md section 4: elliptic cones,
// impratio 10 and the Newton solver keep a held object from creeping.
struct PhysicsConfig {
  double timestep_s = 0.002;
  std::string cone = "elliptic";
  // Friction impedance over normal impedance: 10 (REFERENCE section 4) still let a 13 g cup held at
  // its rim creep out of the pads during pitch (the normal force hops between wall facets); 30
  // holds.
  double impratio = 30.0;
  int solver_iterations = 50;
  // Removes the slow slip of soft friction (REFERENCE.md section 4); 3 let a 13 g cup held at its
  // rim creep 5 cm out of the pads under the pitch motion, 10 hold it.
  int noslip_iterations = 10;
  double contact_timeconst_s = 0.004;  // contact and weld stiffness (>= 2 timesteps)
  // Contacts act from this distance on and hold the surfaces that far apart (MuJoCo's margin);
  // 0 keeps the fingers' final width equal to the object's thickness.
  double contact_margin_m = 0.0;
  // MuJoCo's solimp (dmin, dmax, width m, midpoint, power) of hand-object contacts. A contact
  // settles at a penetration of about (1 - d) / d * A * F / k (A: inverse effective mass, k from
  // the time constant), so light objects (large A) under a 70 N squeeze need d close to 1:
  // MuJoCo's default 0.9-0.95 let the pads sink 2-4 mm into a 13 g cup's 3 mm wall.
  std::array<double, 5> contact_solimp{0.995, 0.9995, 0.0005, 0.5, 2.0};
  // Several contact points per pair of convex geoms (MuJoCo's multiccd): a pad on a flat face
  // then touches over a patch, not at one point that jumps around.
  bool multi_point_contacts = false;
  double torsional_friction_m = 0.005;
  double rolling_friction_m = 0.0001;
  std::array<double, 3> gravity_m_s2{0.0, 0.0, 0.0};  // off: the paper's free-floating setup

  template <class V>
  void visit(V& v) {
    v("timestep_s", timestep_s, in_range(1e-4, 0.01));
    v.choice("cone", cone, {"elliptic", "pyramidal"});
    v("impratio", impratio, in_range(1.0, 100.0));
    v("solver_iterations", solver_iterations, in_range(1, 1000));
    v("noslip_iterations", noslip_iterations, in_range(0, 100));
    v("contact_timeconst_s", contact_timeconst_s, positive());
    v("contact_margin_m", contact_margin_m, in_range(0.0, 0.005));
    v("contact_solimp", contact_solimp);
    v("multi_point_contacts", multi_point_contacts);
    v("torsional_friction_m", torsional_friction_m, non_negative());
    v("rolling_friction_m", rolling_friction_m, non_negative());
    v("gravity_m_s2", gravity_m_s2);
  }
};

// The hand's drive, as Franka's gripper grasps: each finger is a position servo (stiffness
// finger_gain, damping finger_damping, force limited to grip_force_n) whose set point moves at
// closing_speed; once both fingers touch the object each finger squeezes with the grip force
// whatever the object's width. The two finger joints are coupled (equal openings), as the real
// fingers move symmetrically.
// The damping is the servo's own (explicit), not joint damping: MuJoCo 2.2's Euler integrator
// applies joint damping implicitly, after the constraint solver, which absorbed most of each
// contact impulse on the light fingers and let the pads sink through thin walls.
// A finger is driven through a motor and spindle: the drive's inertia (MuJoCo's armature), a
// squeeze force that falls with the finger's speed (a motor's force-speed line) and rises over
// a short ramp keep a finger from doing what a bare 20 g finger under 70 N does when a pad slips
// off an edge: jump 14 mm in one 2 ms step, through a mug's wall.
struct HandConfig {
  double grip_force_n = 70.0;              // per finger (Franka: 70 N continuous)
  double closing_speed_m_s = 0.2;          // per finger (Franka's URDF velocity limit)
  double finger_gain_n_per_m = 2000.0;     // servo stiffness
  double finger_damping_ns_per_m = 40.0;   // servo damping, about critical with the drive inertia
  double finger_drive_inertia_kg = 0.2;    // reflected inertia of the drive, along each finger
  double squeeze_no_load_speed_m_s = 1.0;  // closing speed at which the squeeze force is 0
  double squeeze_ramp_time_s = 0.03;       // the squeeze force rises to the grip force over this
  double hand_mass_kg = 0.73;
  // No pad friction: hand-object contacts take the object's friction (the object's geoms have
  // contact priority), as ACRONYM stores one friction per object (/object/friction) for the pair.

  template <class V>
  void visit(V& v) {
    v("grip_force_n", grip_force_n, positive());
    v("closing_speed_m_s", closing_speed_m_s, positive());
    v("finger_gain_n_per_m", finger_gain_n_per_m, positive());
    v("finger_damping_ns_per_m", finger_damping_ns_per_m, non_negative());
    v("finger_drive_inertia_kg", finger_drive_inertia_kg, non_negative());
    v("squeeze_no_load_speed_m_s", squeeze_no_load_speed_m_s, positive());
    v("squeeze_ramp_time_s", squeeze_ramp_time_s, non_negative());
    v("hand_mass_kg", hand_mass_kg, positive());
    v.retired("pad_friction");  // had no effect (see above); in older datasets' configs
  }
};

struct WorldConfig {
  PhysicsConfig physics;
  HandConfig hand;
  template <class V>
  void visit(V& v) {
    v.section("physics", physics);
    v.section("hand", hand);
  }
};

// The hand asset's MJCF text (assets/panda_hand.xml, embedded at build time).
const std::string& panda_hand_mjcf();

// Held around every mj_loadXML in the process (its parser and error callbacks are global).
std::mutex& mujoco_compile_mutex();

// MJCF text of the world: options, the hand (included) and the object as a free body of mesh
// geoms, one per convex part, with its inertia from the object's mass properties.
std::string world_mjcf(const objects::ObjectModel& object, const WorldConfig& config);

class World {
 public:
  World(const objects::ObjectModel& object, const WorldConfig& config);
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World();

  const mjModel* model() const { return model_; }
  const objects::ObjectModel& object() const { return object_; }
  const WorldConfig& config() const { return config_; }

  // Ids into the model.
  int hand_body = -1, object_body = -1, mocap_index = -1;
  std::array<int, 2> finger_qpos{};  // qpos address of each finger (0 left/+x, 1 right/-x)
  std::array<int, 2> finger_dof{};   // qvel address of each finger
  std::array<int, 2> finger_actuator{};
  std::array<int, 2> pad_geom{};
  std::array<int, 2> finger_body{};
  int hand_qpos = -1, object_qpos = -1, hand_dof = -1, object_dof = -1;
  int object_first_geom = -1, object_geom_count = 0;

 private:
  objects::ObjectModel object_;
  WorldConfig config_;
  mjModel* model_ = nullptr;
};

// Per-worker simulation state of a World.
class WorldData {
 public:
  explicit WorldData(const World& world);
  WorldData(const WorldData&) = delete;
  WorldData& operator=(const WorldData&) = delete;
  ~WorldData();

  const World& world() const { return world_; }
  mjData* data() { return data_; }
  const mjData* data() const { return data_; }

  // Resets to: object at rest at the origin, hand at X_WG at rest with both fingers at
  // `finger_opening_m` (per finger) and commanded to stay there, mocap on the hand.
  void reset(const Pose& X_WG, double finger_opening_m);

  void command_finger_opening(double opening_m);  // per finger, 0..0.04
  // Closes at the closing speed until both fingers touch the object, then squeezes with the
  // grip force (step() moves the set points).
  void command_close();
  void set_hand_target(const Pose& X_WG);  // moves the mocap body
  // One mj_step. Returns false when MuJoCo warned (bad qacc, NaN...) during the step.
  bool step();

  Pose hand_pose() const;    // X_WG of the hand body (the grasp frame)
  Pose object_pose() const;  // X_WO (of the object frame O, not of MuJoCo's body frame)
  // Places the object (qpos only: call mj_forward or step after).
  void set_object_pose(const Pose& X_WO);
  double finger_width() const;  // m, distance between the pads' inner faces
  double finger_speed() const;  // m/s, the faster finger's speed
  // Whether the pad (0 left, 1 right) touches the object; the summed normal force through
  // `normal_force_n` if given.
  bool pad_touches_object(int pad, double* normal_force_n = nullptr) const;
  // Whether any surface of the finger (0 left, 1 right) touches the object: what gripping means.
  bool finger_touches_object(int finger) const;
  double simulated_time() const { return data_->time; }

  // Per-trial changes to the object (robust labels' replicas) without touching the shared
  // World: its centre of mass moved by `com_offset_O` (object axes; MuJoCo's body_ipos, the body
  // frame sitting at the nominal centre of mass) and its geoms' friction coefficients (sliding,
  // torsional, rolling) multiplied by `friction_scale`. The first change makes this worker's own
  // copy of the World's model (mj_copyModel), kept for later trials; each change starts from the
  // World's values. No change (zero offset, scale 1) steps the World's own model again, so a
  // nominal trial is bit for bit what it is without this. Takes effect at the next reset().
  void set_object_perturbation(const Vec3& com_offset_O, double friction_scale);
  // The model reset() and step() use: the World's, or this worker's perturbed copy.
  const mjModel* model() const;

 private:
  void update_close_command();
  struct ModelDeleter {
    void operator()(mjModel* m) const;
  };
  std::unique_ptr<mjModel, ModelDeleter> own_model_;  // made on the first perturbation
  bool perturbed_ = false;                            // step own_model_, not the World's

  const World& world_;
  mjData* data_ = nullptr;
  bool closing_ = false;
  bool squeezing_ = false;
  double squeeze_start_s_ = 0;
};

}  // namespace graspflow::sim
