graspflow_library(graspflow_refine
  SOURCES src/classifier.cc src/execution.cc src/handover.cc src/output.cc src/panda.cc src/refine.cc
  PUBLIC_DEPS graspflow_objects graspflow_grasp_io TBB::tbb)
# Refinement is kinematics and classifiers: it must not reach the simulator (MuJoCo, sim).
graspflow_forbid_links(graspflow_refine TARGETS graspflow_sim graspflow_dataset mujoco::mujoco)

# Speed measurement (not a test): build with --target graspflow-perf-refine.
add_executable(graspflow-perf-refine perf/perf_refine.cc)
target_link_libraries(graspflow-perf-refine PRIVATE graspflow_refine)
graspflow_target_settings(graspflow-perf-refine)
