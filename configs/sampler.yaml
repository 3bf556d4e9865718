# Antipodal (GPD-style) sampler for 'graspflow sample --sampler antipodal' (bench/antipodal_sampler.h).
# The values are the built-in defaults: GPD's algorithm parameters with GraspFlow's Panda hand
# settings (REFERENCE.md section 6). Lengths in metres, angles in degrees.
cloud_points: 8000          # surface samples when sampling from the mesh
curvature_radius_m: 0.01    # neighbourhood of M = sum n n^T
orientations: 8             # hand rotations about the curvature axis in [-90, 90) deg
finger_placements: 10       # lateral offsets searched along the closing axis
finger_width_m: 0.025
outer_diameter_m: 0.13      # outer faces of the open fingers; aperture = 0.13 - 2 x 0.025 = 0.08
hand_depth_m: 0.045         # finger length, fingertips to the palm
hand_height_m: 0.02         # finger extent along the hand's y axis
init_bite_m: 0.01           # first fingertip depth past the sample
deepen_step_m: 0.005        # push-forward step
friction_cone_deg: 20.0
extremal_threshold_m: 0.003 # contacts within this of the outermost point on each side
min_contact_points: 6       # per side
reject_collisions: true     # drop grasps the simulated hand collides with or holds nothing in
batch_samples: 256          # samples per parallel batch (does not change the result)
max_samples: 200000
