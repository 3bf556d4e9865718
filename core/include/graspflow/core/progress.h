// How library code reports to its user: progress of long counted work ("label  12345/100000
// 850/s  ETA 1m40s") and notices (a damaged shard being relabeled, a wait for another task's
// lock, one line per finished object). Library code never writes to stderr itself: it goes
// through the process's Reporter, which the command installs (tools/graspflow: notices on
// stderr, progress redrawn in place only when stderr is a terminal). Without one, nothing is
// shown (tests, embedding). One per process, as MuJoCo's mju_user_warning.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

namespace graspflow {

// A progress display's state, for Reporter::progress.
struct ProgressState {
  std::uint64_t id = 0;  // distinct per Progress of the process
  std::string label;
  std::uint64_t done = 0, total = 0;
  double elapsed_s = 0;
  bool final = false;  // the last report of this work
  // Counts per kind of result ("held 812  dropped 95 ..."), in the order of set_tallies.
  std::vector<std::pair<std::string, std::uint64_t>> tallies;
};

// "label  12345/100000  850/s  ETA 1m40s  held 812  dropped 95" (the final one says "took").
std::string format_progress(const ProgressState& state);

class Reporter {
 public:
  virtual ~Reporter() = default;
  // One line of information for the user; `source` names the work ("label").
  virtual void notice(std::string_view source, std::string_view message) = 0;
  // Whether progress displays are shown at all (none: Progress runs no drawing thread).
  virtual bool shows_progress() const = 0;
  // Called about twice a second while work is counted, and once with final = true.
  virtual void progress(const ProgressState& state) = 0;
};

// Installs `reporter` for the process (nullptr: report nothing); returns the previous one.
Reporter* set_reporter(Reporter* reporter);
// Tells the installed reporter, if any.
void notice(std::string_view source, std::string_view message);

class Progress {
 public:
  // `enabled` false (or a reporter that shows no progress) makes every call a counter update.
  Progress(std::string label, std::uint64_t total, bool enabled = true);
  ~Progress();  // stops the display
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void add(std::uint64_t n = 1) { done_.fetch_add(n, std::memory_order_relaxed); }
  // Names the tallies (at most kMaxTallies) shown beside the count; add_to(k) counts one done
  // item of kind k.
  static constexpr std::size_t kMaxTallies = 8;
  void set_tallies(std::vector<std::string> names);
  void add_to(std::size_t tally) {
    if (tally < kMaxTallies) tallies_[tally].fetch_add(1, std::memory_order_relaxed);
    add();
  }
  void set_label(std::string label);
  std::uint64_t done() const { return done_.load(std::memory_order_relaxed); }
  double elapsed_s() const;
  void finish();  // final redraw and newline

 private:
  void draw(bool final);
  std::uint64_t id_;
  std::string label_;
  std::uint64_t total_;
  std::atomic<std::uint64_t> done_{0};
  std::vector<std::string> tally_names_;
  std::array<std::atomic<std::uint64_t>, kMaxTallies> tallies_{};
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
