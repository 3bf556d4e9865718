graspflow_library(graspflow_refine
  SOURCES src/classifier.cc src/execution.cc src/handover.cc src/output.cc src/panda.cc src/refine.cc
  PUBLIC_DEPS graspflow_sim TBB::tbb)
