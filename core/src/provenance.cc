#include "graspflow/core/provenance.h"

#include <fmt/format.h>

#include "graspflow/core/version.h"

namespace graspflow {

std::string hdf5_version() {
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  return fmt::format("{}.{}.{}", major, minor, release);
}

std::string core_versions_summary() {
  return fmt::format("graspflow {} ({}), HDF5 {}", project_version(), project_revision(),
                     hdf5_version());
}

void write_version_attributes(const h5::Location& loc) {
  h5::set_attr(loc, "graspflow_version", project_version());
  h5::set_attr(loc, "project_revision", project_revision());
  h5::set_attr(loc, "mujoco_version", mujoco_version());
  h5::set_attr(loc, "hdf5_version", hdf5_version());
}

}  // namespace graspflow
