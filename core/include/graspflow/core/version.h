// Versions written into every output, so a file says what made it.
#pragma once

#include <string>

namespace graspflow {

std::string project_version();   // e.g. "0.1.0"
std::string project_revision();  // git revision at configure time, "unknown" outside git
// The MuJoCo release graspflow is built with (CMake's find_package), known without linking
// MuJoCo; sim refuses to simulate with another library (world.cc), so it is the one that ran.
std::string mujoco_version();
// hdf5_version() and core_versions_summary() are graspflow_h5's (provenance.h): graspflow_core
// does not link HDF5.

}  // namespace graspflow
