// What made a file: every HDF5 output of graspflow carries the same version attributes.
#pragma once

#include <string>

#include "graspflow/core/h5.h"

namespace graspflow {

// The HDF5 library's version, as it reports it at run time ("1.10.8").
std::string hdf5_version();
// One line naming the project and HDF5 versions.
std::string core_versions_summary();

// Sets graspflow_version, project_revision, mujoco_version and hdf5_version on `loc`.
void write_version_attributes(const h5::Location& loc);

}  // namespace graspflow
