#include "base/process_pool.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <stdexcept>
#include <thread>

namespace vt {

void ProcessPool::launch(const std::vector<std::string>& args, const std::string& log, int tag) {
  // Everything is prepared before fork(): only async-signal-safe calls in between.
  std::vector<std::string> text = args;
  std::vector<char*> argv;
  argv.reserve(text.size() + 1);
  for (std::string& a : text) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (log_fd < 0 || null_fd < 0) {
    if (log_fd >= 0) ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    throw std::runtime_error("cannot open " + log);
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(null_fd, 0);
    ::dup2(log_fd, 1);
    ::dup2(log_fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(log_fd);
  ::close(null_fd);
  if (pid < 0) throw std::runtime_error("fork failed");
  running_.push_back({pid, tag, std::chrono::steady_clock::now()});
}

std::optional<ProcessPool::Ended> ProcessPool::reap(std::chrono::milliseconds poll) {
  // Each of its own children by pid: waitpid(-1) would also reap a child
  // that another part of the process started, and lose its status.
  for (auto it = running_.begin(); it != running_.end(); ++it) {
    int status = 0;
    if (::waitpid(it->pid, &status, WNOHANG) != it->pid) continue;
    const Ended ended{it->tag, WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status),
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - it->started)
                          .count()};
    running_.erase(it);
    return ended;
  }
  std::this_thread::sleep_for(poll);
  return std::nullopt;
}

std::vector<int> ProcessPool::tags() const {
  std::vector<int> tags;
  for (const Child& c : running_) tags.push_back(c.tag);
  return tags;
}

void ProcessPool::signal_all(int signal) const {
  for (const Child& c : running_) ::kill(c.pid, signal);
}

}  // namespace vt
