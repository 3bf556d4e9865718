# The CI smoke benchmark (tests/bench_smoke_test.cc runs it on a small labeled set with small
# models trained in the test): one unseen object per category, 60 grasps per sampler, S and S+E.
# Fields not given take configs/bench.yaml's defaults. It fails (exit 1) when a threshold below
# is missed.
grasps_per_object: 60
objects:
  split: unseen
  per_category: 1
samplers: [vae, antipodal]
methods: [kl, logd, mh, gradient]
classifier_sets: [S, S+E]
thresholds:
  # The smoke set's box and cylinder are mostly grasped stably before refinement already (the
  # antipodal sampler: about 100 %), so the gate is "KL keeps them" rather than "KL doubles them".
  min_kl_median_improvement: 0.9
  max_budget_excess: 0.1
snapshots:
  grasps: 8
  width: 320
  height: 240
coverage:
  # A small reference keeps the smoke run short (the default: 2000 candidates per object).
  reference_candidates: 240
