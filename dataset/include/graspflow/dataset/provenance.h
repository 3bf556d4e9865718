// What made a labeled file: the version attributes of every output (core/provenance.h) and the
// label protocol of its labels.
#pragma once

#include "graspflow/core/h5.h"
#include "graspflow/core/provenance.h"

namespace graspflow::dataset {

// The label protocol (shake_test.h, kLabelProtocolVersion) of an output that records none: it
// was made before the protocol was recorded.
inline constexpr int kLabelProtocolUnrecorded = 1;
// Every output holding labels carries the protocol they were made under: attribute
// label_protocol (int). Sets it to kLabelProtocolVersion on `loc`.
void write_label_protocol(const h5::Location& loc);
// The attribute label_protocol of `loc`; kLabelProtocolUnrecorded without one.
int read_label_protocol(const h5::Location& loc);

}  // namespace graspflow::dataset
