# graspflow_bench: grasp samplers and benchmarks of refinement.
graspflow_library(graspflow_bench
  SOURCES src/antipodal_sampler.cc src/grasp_file.cc
  PUBLIC_DEPS graspflow_sim TBB::tbb)
