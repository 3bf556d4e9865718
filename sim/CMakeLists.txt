# CGAL (AABB tree distances, mesh repair) in an object library of its own: its headers are slow
# to compile and its target adds -frounding-math, which the rest of sim should not get.
add_library(graspflow_surface_distance OBJECT src/surface_distance.cc src/mesh_repair.cc)
target_include_directories(graspflow_surface_distance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_surface_distance PRIVATE graspflow_core CGAL::CGAL)
graspflow_target_settings(graspflow_surface_distance)

graspflow_library(graspflow_sim
  SOURCES src/acronym.cc src/acronym_relabel.cc src/candidates.cc src/convex_collision.cc src/dataset.cc src/dataset_lock.cc
          src/grasp_checks.cc src/grasp_io.cc src/label_compare.cc src/labeler.cc src/mesh.cc
          src/mesh_collection.cc src/mesh_import.cc src/object.cc src/object_generator.cc src/object_io.cc
          src/primitives.cc src/provenance.cc src/shake_test.cc src/shard_tools.cc
          src/trial_trace.cc src/world.cc
  PUBLIC_DEPS graspflow_core mujoco::mujoco TBB::tbb
  PRIVATE_DEPS PkgConfig::QHULL fcl assimp::assimp nlohmann_json::nlohmann_json
               graspflow_surface_distance)

# The hand asset is compiled into the library so the tool runs from any folder.
file(READ ${PROJECT_SOURCE_DIR}/assets/panda_hand.xml GRASPFLOW_HAND_XML)
configure_file(src/hand_asset.cc.in ${CMAKE_CURRENT_BINARY_DIR}/hand_asset.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/panda_hand.xml)
target_sources(graspflow_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/hand_asset.cc)

# Off-screen rendering and observations (OSMesa): a library of its own so the labeler does not
# depend on GL.
graspflow_library(graspflow_render
  SOURCES src/render.cc src/observation.cc src/trace_sheet.cc
  PUBLIC_DEPS graspflow_sim
  PRIVATE_DEPS PkgConfig::OSMESA)
