// This process's CPU time and peak memory so far (getrusage), for the summaries of long commands:
// a cluster user sizes --mem and reads core-hours from them.
#pragma once

#include <sys/resource.h>

namespace graspflow::cli {

struct ResourceUsage {
  double cpu_s = 0;           // user + system, all threads
  double peak_memory_mb = 0;  // resident set, MiB
};

inline ResourceUsage resource_usage() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * t.tv_usec; };
  return {seconds(usage.ru_utime) + seconds(usage.ru_stime),
          static_cast<double>(usage.ru_maxrss) / 1024.0};
}

}  // namespace graspflow::cli
