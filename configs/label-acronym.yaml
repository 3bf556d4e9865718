# The label preset for comparisons with ACRONYM (graspflow label --acronym uses it when no
# --config is given; `graspflow config label-acronym` prints it in full). Everything not listed
# here is configs/label.yaml's default (a test checks that this file loads as that preset).
# ACRONYM's FleX labels are robust labels (REFERENCE.md 3b): NVIDIA's FleX shake scene runs each
# grasp as several perturbed copies and calls it positive when at least half of them succeed.
robust:
  replicas: 5                  # copies of each grasp, replica 0 the nominal pose (FleX's count is not published; 5 keeps the cost at most 5x)
  position_sigma_m: [0.0025, 0.0025, 0.0025]  # FleX's position noise, 2.5 mm (per grasp-frame axis)
  rotation_sigma_rad: 0.01     # FleX's rotation noise, 0.01 rad
  com_sigma_m: 0.01            # FleX's centre-of-mass noise, 1 cm
  friction_sigma: 0            # FleX perturbs no friction
  success_threshold: 0.5       # FleX's binSuccessThrshldFlex: positive when half succeed
  stop_when_decided: true      # stop once the label is decided (the same labels as all 5)
