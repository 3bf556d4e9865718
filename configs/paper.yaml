# The paper's scale (reference section 7): 5000 grasps per object and sampler on the 20 unseen
# objects, GraspFlow KL and logD with 50 iterations against MH at matched compute and gradient
# ascent. Fields not given take configs/bench.yaml's defaults. About 25x the default recipe's
# time (see docs/performance.md).
grasps_per_object: 5000
