# Objects and meshes: generation, import and repair, convex decomposition, object sets and grasp
# files on disk. No physics: this target does not link MuJoCo, so nothing here can reach it.

# CGAL (AABB tree distances, mesh repair) in an object library of its own: its headers are slow
# to compile and its target adds -frounding-math, which the rest should not get.
add_library(graspflow_surface_distance OBJECT src/surface_distance.cc src/mesh_repair.cc)
target_include_directories(graspflow_surface_distance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_surface_distance PRIVATE graspflow_core CGAL::CGAL)
graspflow_target_settings(graspflow_surface_distance)

graspflow_library(graspflow_objects
  SOURCES src/grasp_io.cc src/mesh.cc src/mesh_collection.cc src/mesh_import.cc src/object.cc
          src/object_generator.cc src/object_io.cc src/primitives.cc
  PUBLIC_DEPS graspflow_core
  PRIVATE_DEPS PkgConfig::QHULL assimp::assimp nlohmann_json::nlohmann_json
               graspflow_surface_distance)
