// Child processes, a bounded number at a time: what `sweep --jobs` runs its
// cases in, so that a crash or a blow-up stays in its own process and the
// parent only schedules and reports.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace vt {

class ProcessPool {
 public:
  struct Ended {
    int tag;          // the launch's tag
    int code;         // exit status, or 128 + the signal that killed it
    double seconds;   // wall time from launch to exit
  };

  explicit ProcessPool(int jobs) : jobs_(jobs) {}
  bool full() const { return static_cast<int>(running_.size()) >= jobs_; }
  bool empty() const { return running_.empty(); }
  // The tags of the running children, in launch order.
  std::vector<int> tags() const;

  // Starts `args` (args[0] a path) with stdin from /dev/null and stdout and
  // stderr appended to `log`. Throws std::runtime_error when it cannot.
  void launch(const std::vector<std::string>& args, const std::string& log, int tag);
  // One of its children that ended, waiting up to `poll` for one; none if
  // none did. Other children of the process are left alone.
  std::optional<Ended> reap(std::chrono::milliseconds poll);
  // Sends `signal` to every running child.
  void signal_all(int signal) const;

 private:
  struct Child {
    pid_t pid;
    int tag;
    std::chrono::steady_clock::time_point started;
  };
  int jobs_;
  std::vector<Child> running_;
};

}  // namespace vt
