# graspflow refine: defaults (this file must stay equal to RefineConfig's defaults; a test checks).
# Formulas and units: refine/include/graspflow/refine/config.h.
method: kl            # kl | logd | js | mh | gradient (the --method option overrides)
iterations: 50        # T (the --iterations option overrides)
classifiers: [execution, handover]  # the --classifiers option overrides
flow:                 # Euler-Maruyama: paper settings (real robot)
  eta_trans: 1e-05    # m^2 per logit
  eta_rot: 0.0001     # rad^2 per logit
  gamma: 0.0001
  freeze_above: 1     # freeze grasps whose score P exceeds this (1: never)
mh:
  translation_step_m: 0.02   # uniform +- per axis
  rotation_step_rad: 0.1     # uniform +- per axis of the rotation vector (right perturbation)
gradient:
  eta_trans: 1
  eta_rot: 1
  max_translation_step_m: 0.01
budget:               # 0: none
  max_evaluations: 0
  max_wall_s: 0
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
  form: relative      # relative | literal
  part: handle
  point_z_m: 0
