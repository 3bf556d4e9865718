// Versions written into every output, so a file says what made it.
#pragma once

#include <string>

namespace graspflow {

std::string project_version();   // e.g. "0.1.0"
std::string project_revision();  // git revision at configure time, "unknown" outside git
std::string hdf5_version();
// One line naming the project and library versions (MuJoCo's is added by sim).
std::string core_versions_summary();

}  // namespace graspflow
