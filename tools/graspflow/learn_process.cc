// graspflow-learn's side of learn_commands.h: LibTorch is linked here, so the learning bodies
// (learn_*.cc) run in this process.
#include <cstdlib>

#include "learn_commands.h"

namespace graspflow::cli {

// The hand-over mark is for this process only: a graspflow it starts (a script, a job) hands
// over afresh.
void start_process(int /*argc*/, char** /*argv*/) { ::unsetenv(kHandoverVariable); }

void ensure_libtorch(const std::string& /*command*/) {}

}  // namespace graspflow::cli
