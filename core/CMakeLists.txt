execute_process(COMMAND git describe --always --dirty --abbrev=12
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE GRASPFLOW_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE git_result)
if(NOT git_result EQUAL 0 OR GRASPFLOW_REVISION STREQUAL "")
  set(GRASPFLOW_REVISION "unknown")
endif()
configure_file(src/version.cc.in ${CMAKE_CURRENT_BINARY_DIR}/version.cc @ONLY)

graspflow_library(graspflow_core
  SOURCES src/atomic_file.cc src/child_process.cc src/config.cc src/file_lock.cc src/h5.cc src/hash.cc src/job_lock.cc src/resumable_job.cc src/pose.cc src/progress.cc src/provenance.cc src/rng.cc
          ${CMAKE_CURRENT_BINARY_DIR}/version.cc
  PUBLIC_DEPS Eigen3::Eigen fmt::fmt yaml-cpp hdf5::hdf5)
