# Labeling (graspflow label). Holds exactly the defaults of graspflow::sim::LabelConfig
# (a test checks it); print them with `graspflow config label`. Units: metres, seconds,
# newtons, kilograms, degrees where a name says so.
seed: 1
grasps_per_object: 2000        # ACRONYM's count per object
world:
  physics:
    timestep_s: 0.002
    cone: elliptic             # elliptic cones + a high impratio keep a held object from creeping
    impratio: 30
    solver_iterations: 50
    noslip_iterations: 10
    contact_timeconst_s: 0.004 # contact and weld stiffness, >= 2 timesteps
    contact_margin_m: 0         # MuJoCo margin: contacts act (and rest) this far apart
    contact_solimp: [0.995, 0.9995, 0.0005, 0.5, 2]  # stiff: a light object under 70 N must not let the pads sink in
    multi_point_contacts: false
    torsional_friction_m: 0.005
    rolling_friction_m: 0.0001
    gravity_m_s2: [0, 0, 0]    # the paper's free-floating setup
  hand:
    grip_force_n: 70           # per finger, Franka's continuous force
    closing_speed_m_s: 0.2        # Franka URDF velocity limit; squeeze once both pads touch
    finger_gain_n_per_m: 2000
    finger_damping_ns_per_m: 40    # servo damping (explicit), about critical with the drive inertia
    finger_drive_inertia_kg: 0.2   # reflected inertia of the finger drive (MuJoCo armature)
    squeeze_no_load_speed_m_s: 1   # squeeze force falls linearly with closing speed, to 0 here
    squeeze_ramp_time_s: 0.03      # squeeze force rises to the grip force over this
    hand_mass_kg: 0.73
candidates:
  antipodal_fraction: 0.5      # share of candidate groups from ACRONYM's antipodal sampler
  rolls: 12                    # candidates per group (rolls about the closing axis)
  max_width_m: 0.08
  uniform_margin_m: 0.02
  max_attempts: 200
shake:
  close_time_s: 0.25
  settle_time_s: 0.02
  motions: [forward, pitch_up, pitch_down]
  translation_m: 0.1           # the paper's 10 cm forward and back
  rotation_deg: 30             # the paper's 30 deg pitch and back
  rotation_axis: [1, 0, 0]     # pitch about the closing axis (the line through both pads)
  arm_limits:                  # the Panda's Cartesian limits (libfranka rate_limiting.h): each leg is timed to them
    translation_velocity_m_s: 1.7
    translation_acceleration_m_s2: 13
    translation_jerk_m_s3: 6500
    rotation_velocity_rad_s: 2.5
    rotation_acceleration_rad_s2: 25
    rotation_jerk_rad_s3: 12500
  translation_time_s: 0        # 0: timed from arm_limits (0.44 s for 10 cm); a fixed time must be within them
  rotation_time_s: 0           # 0: timed from arm_limits (0.84 s for 30 deg)
  min_final_width_m: 0         # held = object in gripper: both fingers touch it, opening above this (GraspFlow: 0.0053)
  hold_translation_m: 0        # optional limits on the centre of mass's motion in the hand (0: off)
  hold_rotation_deg: 0
  lost_distance_m: 0.05        # stop early: no finger touches it and its centre of mass moved this far
  stall_speed_m_s: 0.002
robust:                        # robust labels as NVIDIA's FleX shake scene made ACRONYM's (REFERENCE.md 3b); configs/label-acronym.yaml turns them on
  replicas: 1                  # copies of each grasp; 1 = the nominal trial only (the plain shake test); FleX ran many, label-acronym 5
  position_sigma_m: [0.0025, 0.0025, 0.0025]  # pose noise along the grasp frame's x (closing), y, z (approach): FleX's 2.5 mm
  rotation_sigma_rad: 0.01     # rotation-vector noise, about the grasp frame's origin: FleX's 0.01 rad
  com_sigma_m: 0.01            # centre-of-mass offset per object axis: FleX's 1 cm
  friction_sigma: 0            # friction times exp(sigma N(0,1)); FleX perturbs no friction (its friction is fixed at 1.0)
  success_threshold: 0.5       # held when this share of the replicas holds: FleX's binSuccessThrshldFlex
  stop_when_decided: true      # stop once the replicas left cannot change the label (graspflow's; same labels, fewer trials)
shards:
  shard_size: 100000
  deflate_level: 4
