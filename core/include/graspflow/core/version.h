// Versions written into every output, so a file says what made it.
#pragma once

#include <string>

namespace graspflow {

std::string project_version();   // e.g. "0.1.0"
std::string project_revision();  // git revision at configure time, "unknown" outside git
std::string hdf5_version();
// The MuJoCo release graspflow is built with (CMake's find_package), known without linking
// MuJoCo; sim refuses to simulate with another library (world.cc), so it is the one that ran.
std::string mujoco_version();
// One line naming the project and HDF5 versions.
std::string core_versions_summary();

}  // namespace graspflow
