execute_process(COMMAND git describe --always --dirty --abbrev=12
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE GRASPFLOW_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE git_result)
if(NOT git_result EQUAL 0 OR GRASPFLOW_REVISION STREQUAL "")
  set(GRASPFLOW_REVISION "unknown")
endif()
configure_file(src/version.cc.in ${CMAKE_CURRENT_BINARY_DIR}/version.cc @ONLY)

graspflow_library(graspflow_core
  SOURCES src/atomic_file.cc src/child_process.cc src/config.cc src/file_lock.cc src/hash.cc src/job_lock.cc src/resumable_job.cc src/pose.cc src/progress.cc src/rng.cc
          ${CMAKE_CURRENT_BINARY_DIR}/version.cc
  PUBLIC_DEPS Eigen3::Eigen fmt::fmt yaml-cpp)
# No HDF5 in graspflow_core: a target that writes or reads HDF5 files links graspflow_h5 (h5.h,
# provenance.h), the only target linking HDF5 and the only one whose users get its headers.
graspflow_forbid_links(graspflow_core TARGETS hdf5::hdf5 FILES "^libhdf5")

graspflow_library(graspflow_h5
  SOURCES src/h5.cc src/provenance.cc
  PUBLIC_DEPS graspflow_core hdf5::hdf5)
