# The refinement benchmark (graspflow bench). Holds exactly the defaults of
# graspflow::bench::BenchConfig (a test checks it); bench/include/graspflow/bench/benchmark.h
# documents the protocol. The default recipe: 200 grasps per object and sampler on the 20 unseen
# built-in objects (the paper: 5000, configs/paper.yaml).
seed: 1
grasps_per_object: 200
objects:
  split: unseen
  per_category: 0
samplers: [vae, antipodal]
methods: [kl, logd, mh, gradient]
classifier_sets: [S, S+E, S+E+H]
flow_iterations: 50
gradient_iterations: 50
mh_match: cost
gradient_cost: 0
zero_before: exclude
models:
  stability: out/models/stability.pt
  vae: out/models/vae.pt
flow:
  eta_trans: 1e-05
  eta_rot: 0.0001
  gamma: 0.0001
  freeze_above: 1
mh:
  translation_step_m: 0.02
  rotation_step_rad: 0.1
gradient:
  eta_trans: 1
  eta_rot: 1
  max_translation_step_m: 0.01
execution:
  C: 100
  w_th: 0.04
  q7_samples: 100
  q7_margin_rad: 0.2
  refine_q7: true
  warm_start: true
  warm_start_window_rad: 0.1
  warm_start_samples: 3
  unreachable_gain: 10
  reach_rad_per_m: 10
  object_position_in_base_m: [0.5, 0, 0.1]
  object_rpy_in_base_rad: [0, 0, 0]
handover:
  C: 10
  p_th_m: 0.04
  form: relative
  part: handle
  point_z_m: 0
antipodal:
  cloud_points: 8000
  curvature_radius_m: 0.01
  orientations: 8
  finger_placements: 10
  finger_width_m: 0.025
  outer_diameter_m: 0.13
  hand_depth_m: 0.045
  hand_height_m: 0.02
  init_bite_m: 0.01
  deepen_step_m: 0.005
  friction_cone_deg: 20
  extremal_threshold_m: 0.003
  min_contact_points: 6
  reject_collisions: true
  batch_samples: 256
  max_samples: 200000
clouds:
  clouds: 2
  azimuth_step_deg: 22.5
  observation:
    views: 4
    distance_m: 0.5
    elevation_deg: -30
    azimuth_offset_deg: 45
    width: 640
    height: 480
    fovy_deg: 45
    depth_noise_m: 0
    voxel_m: 0.003
    normal_radius_m: 0.01
    points: 1024
    seed: 0
judge:
  world:
    physics:
      timestep_s: 0.002
      cone: elliptic
      impratio: 30
      solver_iterations: 50
      noslip_iterations: 10
      contact_timeconst_s: 0.004
      contact_margin_m: 0         # MuJoCo margin: contacts act (and rest) this far apart
      contact_solimp: [0.995, 0.9995, 0.0005, 0.5, 2]
      multi_point_contacts: false
      torsional_friction_m: 0.005
      rolling_friction_m: 0.0001
      gravity_m_s2: [0, 0, 0]
    hand:
      grip_force_n: 70
      closing_speed_m_s: 0.2
      finger_gain_n_per_m: 2000
      finger_damping_ns_per_m: 40    # servo damping (explicit), about critical with the drive inertia
      finger_drive_inertia_kg: 0.2   # reflected inertia of the finger drive (MuJoCo armature)
      squeeze_no_load_speed_m_s: 1   # squeeze force falls linearly with closing speed, to 0 here
      squeeze_ramp_time_s: 0.03      # squeeze force rises to the grip force over this
      hand_mass_kg: 0.73
  shake:
    close_time_s: 0.25
    settle_time_s: 0.02
    motions: [forward, pitch_up, pitch_down]
    translation_m: 0.1
    rotation_deg: 30
    rotation_axis: [1, 0, 0]
    arm_limits:
      translation_velocity_m_s: 1.7
      translation_acceleration_m_s2: 13
      translation_jerk_m_s3: 6500
      rotation_velocity_rad_s: 2.5
      rotation_acceleration_rad_s2: 25
      rotation_jerk_rad_s3: 12500
    translation_time_s: 0
    rotation_time_s: 0
    min_final_width_m: 0
    hold_translation_m: 0
    hold_rotation_deg: 0
    lost_distance_m: 0.05
    stall_speed_m_s: 0.002
thresholds:
  min_kl_median_improvement: 0
  max_budget_excess: 0.1
snapshots:
  enabled: true
  grasps: 12
  width: 480
  height: 360
# Coverage beside success (bench/include/graspflow/bench/coverage.h): per object, a reference of
# reference_candidates candidates from the labeler's sampler (these candidates settings, as in
# configs/label.yaml), judged like the samples; a grasp's coverage neighbourhood is radius_m
# between pad centres and angle_deg of rotation (a turn by pi about the approach axis is the
# same grasp).
coverage:
  enabled: true
  reference_candidates: 2000
  radius_m: 0.02
  angle_deg: 30
  candidates:
    antipodal_fraction: 0.5
    rolls: 12
    max_width_m: 0.08
    uniform_margin_m: 0.02
    max_attempts: 200
