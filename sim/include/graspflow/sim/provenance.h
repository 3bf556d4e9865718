// What made a file: every HDF5 output of graspflow carries the same version attributes.
#pragma once

#include "graspflow/core/h5.h"

namespace graspflow::sim {

// Sets graspflow_version, project_revision, mujoco_version and hdf5_version on `loc`.
void write_version_attributes(const h5::Location& loc);

// The label protocol (shake_test.h, kLabelProtocolVersion) of an output that records none: it
// was made before the protocol was recorded.
inline constexpr int kLabelProtocolUnrecorded = 1;
// Every output holding labels carries the protocol they were made under: attribute
// label_protocol (int). Sets it to kLabelProtocolVersion on `loc`.
void write_label_protocol(const h5::Location& loc);
// The attribute label_protocol of `loc`; kLabelProtocolUnrecorded without one.
int read_label_protocol(const h5::Location& loc);

}  // namespace graspflow::sim
