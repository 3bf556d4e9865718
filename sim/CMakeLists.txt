# Physics: the MuJoCo world, contacts (convex_collision), candidates, geometric checks, the
# shake test and the labeler, whose result per grasp is a plain GraspRecord (grasp_record.h).
# Files of labeled data (shards, dataset folders, ACRONYM files, traces) are dataset/'s, which
# links this target; this target can reach neither dataset/ nor HDF5 (checked below).
graspflow_library(graspflow_sim
  SOURCES src/candidates.cc src/convex_collision.cc src/grasp_checks.cc
          src/labeler.cc src/shake_test.cc src/world.cc
  PUBLIC_DEPS graspflow_objects mujoco::mujoco TBB::tbb
  PRIVATE_DEPS fcl)
graspflow_forbid_links(graspflow_sim
  TARGETS graspflow_dataset graspflow_h5 graspflow_grasp_io hdf5::hdf5
  FILES "^libhdf5")

# The hand asset is compiled into the library so the tool runs from any folder.
file(READ ${PROJECT_SOURCE_DIR}/assets/panda_hand.xml GRASPFLOW_HAND_XML)
configure_file(src/hand_asset.cc.in ${CMAKE_CURRENT_BINARY_DIR}/hand_asset.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/panda_hand.xml)
target_sources(graspflow_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/hand_asset.cc)
