#include "graspflow/core/provenance.h"

#include "graspflow/core/version.h"

namespace graspflow {

void write_version_attributes(const h5::Location& loc) {
  h5::set_attr(loc, "graspflow_version", project_version());
  h5::set_attr(loc, "project_revision", project_revision());
  h5::set_attr(loc, "mujoco_version", mujoco_version());
  h5::set_attr(loc, "hdf5_version", hdf5_version());
}

}  // namespace graspflow
