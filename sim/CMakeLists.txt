graspflow_library(graspflow_sim
  SOURCES src/grasp_io.cc src/mesh.cc src/mesh_import.cc src/object.cc src/object_generator.cc
          src/object_io.cc
  PUBLIC_DEPS graspflow_core mujoco::mujoco
  PRIVATE_DEPS PkgConfig::QHULL assimp::assimp nlohmann_json::nlohmann_json)
