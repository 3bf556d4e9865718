graspflow_library(graspflow_sim
  SOURCES src/grasp_io.cc src/mesh.cc src/object.cc
  PUBLIC_DEPS graspflow_core mujoco::mujoco
  PRIVATE_DEPS PkgConfig::QHULL)
