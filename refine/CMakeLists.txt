graspflow_library(graspflow_refine
  SOURCES src/classifier.cc src/execution.cc src/handover.cc src/output.cc src/panda.cc src/refine.cc
  PUBLIC_DEPS graspflow_sim TBB::tbb)

# Benchmark command (not a test): build with --target graspflow-bench-refine.
add_executable(graspflow-bench-refine bench/bench_refine.cc)
target_link_libraries(graspflow-bench-refine PRIVATE graspflow_refine)
graspflow_target_settings(graspflow-bench-refine)
