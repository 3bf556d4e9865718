# The benchmark of tools/run-default's small pipeline: the 20 unseen built-in objects, 40 grasps
# per sampler. Fields not given take configs/bench.yaml's defaults.
grasps_per_object: 40
models:
  stability: out/quick/models/stability.pt
  vae: out/quick/models/vae.pt
coverage:
  reference_candidates: 600  # a smaller reference for the small pipeline (default 2000)
