# Objects and meshes: generation, import and repair, convex decomposition, object sets on disk.
# No physics and no HDF5: graspflow_objects links neither MuJoCo nor HDF5 (checked below), so
# nothing here, and nothing in sim/ above it, can reach them. Grasp-pose files (HDF5) are
# graspflow_grasp_io's.

# CGAL (AABB tree distances, mesh repair) in an object library of its own: its headers are slow
# to compile and its target adds -frounding-math, which the rest should not get.
add_library(graspflow_surface_distance OBJECT src/surface_distance.cc src/mesh_repair.cc)
target_include_directories(graspflow_surface_distance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_surface_distance PRIVATE graspflow_core CGAL::CGAL)
graspflow_target_settings(graspflow_surface_distance)

graspflow_library(graspflow_objects
  SOURCES src/mesh.cc src/mesh_collection.cc src/mesh_import.cc src/object.cc
          src/object_generator.cc src/object_io.cc src/primitives.cc
  PUBLIC_DEPS graspflow_core
  PRIVATE_DEPS PkgConfig::QHULL assimp::assimp nlohmann_json::nlohmann_json
               graspflow_surface_distance)
graspflow_forbid_links(graspflow_objects TARGETS mujoco::mujoco graspflow_h5 hdf5::hdf5
                         FILES "^libmujoco" "^libhdf5")

# Grasp-pose files (grasp_io.h: /transforms, ACRONYM's /grasps/transforms), in HDF5: a target of
# its own so that graspflow_objects, and sim above it, need no HDF5.
graspflow_library(graspflow_grasp_io
  SOURCES src/grasp_io.cc
  PUBLIC_DEPS graspflow_objects graspflow_h5)

# Our decomposition against CGAL's exact convex_decomposition_3 (not a test; docs/mesh-import.md,
# "Against CGAL's convex decomposition"): build with --target graspflow-perf-decomposition. It
# links CGAL itself; graspflow_objects still reaches CGAL only through graspflow_surface_distance.
add_executable(graspflow-perf-decomposition perf/perf_decomposition.cc)
target_link_libraries(graspflow-perf-decomposition PRIVATE graspflow_objects CGAL::CGAL)
graspflow_target_settings(graspflow-perf-decomposition)
# GCC 12 warns inside CGAL's self_intersections.h (an Epeck temporary), not in our code.
target_compile_options(graspflow-perf-decomposition PRIVATE -Wno-maybe-uninitialized)
