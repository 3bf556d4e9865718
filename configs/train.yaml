# Training the learned models (graspflow train stability|vae). Holds exactly the defaults of
# graspflow::learn::TrainConfig (a test checks it); learn/include/graspflow/learn/train.h documents
# every field.
seed: 1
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
stability:
  neighbours: 96
  point_layers: [64, 64, 128]
  head_layers: [128, 64]
  coordinate_scale_m: 0.1
  epochs: 8
  batch: 256
  learning_rate: 0.001
  weight_decay: 0
  bce_weight: 0.85
  aux_rotation_weight: 0.149
  aux_translation_weight: 0.001
  augment_rotation: true
  augment_translation_m: 0.1
  positive_mining:
    per_positive: 2
    sigma_translation_m: 0.01
    sigma_rotation_rad: 0.15
  negative_mining:
    per_positive: 2
    sigma_translation_m: 0.04
    sigma_rotation_rad: 0.6
  far_mining:
    large_per_positive: 1
    large_sigma_translation_m: 0.1
    beyond_per_positive: 1
    beyond_min_m: 0.05
    beyond_max_m: 0.25
    inside_per_positive: 1
    inside_min_m: 0.02
    inside_max_m: 0.1
  validation_per_category: 1
vae:
  latent_size: 2
  conditioning: anchor
  anchor_layers: [128]
  anchor_weight: 0.02
  cloud_layers: [64, 128, 256]
  mlp_layers: [256, 256]
  coordinate_scale_m: 0.1
  kl_weight: 0.01
  kl_warmup_epochs: 5
  epochs: 30
  batch: 128
  learning_rate: 0.001
  augment_rotation: true
  validation_per_category: 1
