// What made a file: every HDF5 output of graspflow carries the same version attributes.
#pragma once

#include "graspflow/core/h5.h"

namespace graspflow {

// Sets graspflow_version, project_revision, mujoco_version and hdf5_version on `loc`.
void write_version_attributes(const h5::Location& loc);

}  // namespace graspflow
