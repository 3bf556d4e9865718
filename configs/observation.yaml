# Observation for 'graspflow observe --config' (sim/observation.h): cameras around the object,
# fused depth, farthest-point downsampling. The values are the built-in defaults.
views: 4
distance_m: 0.5         # camera to the object's bounding-box centre
elevation_deg: -30.0    # negative: cameras above, looking down (MuJoCo's convention)
azimuth_offset_deg: 45.0
width: 640              # pixels
height: 480
fovy_deg: 45.0          # vertical field of view
depth_noise_m: 0.0      # Gaussian depth noise (standard deviation), seeded
voxel_m: 0.003          # fusion grid
normal_radius_m: 0.01   # PCA neighbourhood of the normals
points: 1024            # farthest-point sampled
seed: 0
