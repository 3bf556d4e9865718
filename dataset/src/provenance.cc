#include "graspflow/dataset/provenance.h"

#include "graspflow/sim/shake_test.h"

namespace graspflow::dataset {

using sim::kLabelProtocolVersion;

void write_label_protocol(const h5::Location& loc) {
  h5::set_attr(loc, "label_protocol", std::int64_t{kLabelProtocolVersion});
}

int read_label_protocol(const h5::Location& loc) {
  if (!h5::has_attr(loc, "label_protocol")) return kLabelProtocolUnrecorded;
  return static_cast<int>(h5::attr_int(loc, "label_protocol"));
}

}  // namespace graspflow::dataset
