// Progress of long work on a terminal: "label  12345/100000  850/s  ETA 1m40s", redrawn in place
// twice a second on stderr, only when stderr is a terminal (logs and CI stay clean).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

namespace graspflow {

class Progress {
 public:
  // `enabled` false (or stderr not a terminal) makes every call a counter update only.
  Progress(std::string label, std::uint64_t total, bool enabled = true);
  ~Progress();  // stops the display
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void add(std::uint64_t n = 1) { done_.fetch_add(n, std::memory_order_relaxed); }
  void set_label(std::string label);
  std::uint64_t done() const { return done_.load(std::memory_order_relaxed); }
  double elapsed_s() const;
  void finish();  // final redraw and newline

 private:
  void draw(bool final);
  std::string label_;
  std::uint64_t total_;
  std::atomic<std::uint64_t> done_{0};
  std::chrono::steady_clock::time_point start_;
  bool display_;
  bool stopped_ = false;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::thread thread_;
};

// "1h02m", "3m05s", "12s".
std::string format_duration(double seconds);

}  // namespace graspflow
