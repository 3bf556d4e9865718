# Training for tools/run-default's small pipeline (fewer epochs, one cloud per object). Fields not
# given take configs/train.yaml's defaults.
clouds:
  clouds: 1
stability:
  epochs: 3
vae:
  epochs: 15
