# Physics (the MuJoCo world, candidates, checks, the shake test, the labeler) and labeled data on
# disk (dataset folders and shards, ACRONYM files, label comparison, trial traces).
graspflow_library(graspflow_sim
  SOURCES src/acronym.cc src/acronym_relabel.cc src/candidates.cc src/convex_collision.cc
          src/dataset.cc src/grasp_checks.cc src/grasp_fields.cc
          src/label_compare.cc src/shard.cc
          src/labeler.cc src/provenance.cc src/shake_test.cc src/shard_tools.cc
          src/trial_trace.cc src/world.cc
  PUBLIC_DEPS graspflow_objects mujoco::mujoco TBB::tbb
  PRIVATE_DEPS fcl nlohmann_json::nlohmann_json)

# The hand asset is compiled into the library so the tool runs from any folder.
file(READ ${PROJECT_SOURCE_DIR}/assets/panda_hand.xml GRASPFLOW_HAND_XML)
configure_file(src/hand_asset.cc.in ${CMAKE_CURRENT_BINARY_DIR}/hand_asset.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/panda_hand.xml)
target_sources(graspflow_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/hand_asset.cc)
