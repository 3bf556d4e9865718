graspflow_library(graspflow_refine
  SOURCES src/panda.cc
  PUBLIC_DEPS graspflow_sim TBB::tbb)
