// The parent's side of the sandboxed checkpoint reader (the child's is in
// checkpoint_reader_child.cpp).
#include "checkpoint/checkpoint_sandbox.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <optional>
#include <system_error>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "checkpoint/detail/checkpoint_stream.hpp"

namespace vt {

namespace {

using Clock = std::chrono::steady_clock;

constexpr std::int64_t kMiB = 1 << 20;

// The answer did not come before the deadline.
struct ReaderTimeout {};

// The read end of the child's stdout, non-blocking, read with a deadline;
// the small records come out of a buffer, large arrays straight from the
// pipe.
class PipeSource : public ByteSource {
 public:
  PipeSource(int fd, Clock::time_point deadline, const std::string& path)
      : fd_(fd), deadline_(deadline), path_(path), buffer_(kBufferBytes) {}

  void read(void* data, std::size_t n) override {
    auto* at = static_cast<char*>(data);
    const std::size_t buffered = std::min(n, end_ - begin_);
    std::memcpy(at, buffer_.data() + begin_, buffered);
    begin_ += buffered;
    at += buffered;
    n -= buffered;
    if (n >= kBufferBytes) return read_fully(at, n);
    while (n > 0) {
      begin_ = 0;
      end_ = read_some(buffer_.data(), kBufferBytes);
      const std::size_t taken = std::min(n, end_);
      std::memcpy(at, buffer_.data(), taken);
      begin_ = taken;
      at += taken;
      n -= taken;
    }
  }

 private:
  static constexpr std::size_t kBufferBytes = 1 << 16;

  void read_fully(char* at, std::size_t n) {
    while (n > 0) {
      const std::size_t got = read_some(at, n);
      at += got;
      n -= got;
    }
  }
  // At least one byte.
  std::size_t read_some(char* at, std::size_t n) {
    for (;;) {
      const ssize_t got = ::read(fd_, at, n);
      if (got > 0) return static_cast<std::size_t>(got);
      if (got == 0)
        throw CheckpointError(
            fmt::format("{}: the checkpoint reader's answer is malformed: it ends early", path_));
      if (errno == EAGAIN) wait_readable();
      else if (errno != EINTR)
        throw CheckpointError(fmt::format("{}: cannot read the checkpoint reader's answer: {}",
                                          path_, std::strerror(errno)));
    }
  }
  void wait_readable() const {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline_ - Clock::now());
    if (left.count() <= 0) throw ReaderTimeout{};
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(left.count(), 1 << 30)));
  }

  int fd_;
  Clock::time_point deadline_;
  const std::string& path_;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0;  // the unread bytes of buffer_
};

// A pipe's two ends, closed on every path out.
struct Pipe {
  int read = -1, write = -1;
  Pipe() {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0)
      throw CheckpointError(fmt::format("cannot make a pipe: {}", std::strerror(errno)));
    read = fds[0];
    write = fds[1];
    // Fewer, larger transfers for a large state (best effort).
    ::fcntl(read, F_SETPIPE_SZ, 1 << 20);
    ::fcntl(read, F_SETFL, O_NONBLOCK);
  }
  ~Pipe() {
    close_write();
    close_read();
  }
  void close_write() {
    if (write >= 0) ::close(write);
    write = -1;
  }
  void close_read() {
    if (read >= 0) ::close(read);
    read = -1;
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
};

// The reader process: stdout into `out`, stdin and stderr /dev/null, no
// other file, default signal handling and an empty signal mask whatever
// the parent set. posix_spawn, not fork: the parent may be multi-threaded
// (OpenMP) and large. Killed and reaped if still running when destroyed.
class ReaderProcess {
 public:
  ReaderProcess(const std::vector<std::string>& args, int out) {
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&files, out, 1);
    posix_spawn_file_actions_addopen(&files, 2, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addclosefrom_np(&files, 3);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t none, all;
    sigemptyset(&none);
    sigfillset(&all);
    posix_spawnattr_setsigmask(&attributes, &none);
    posix_spawnattr_setsigdefault(&attributes, &all);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    const int error = ::posix_spawn(&pid_, argv[0], &files, &attributes, argv.data(), environ);
    posix_spawnattr_destroy(&attributes);
    posix_spawn_file_actions_destroy(&files);
    if (error != 0) throw std::system_error(error, std::generic_category());
  }
  ~ReaderProcess() {
    if (!reaped_) {
      ::kill(pid_, SIGKILL);
      wait_blocking();
    }
  }
  ReaderProcess(const ReaderProcess&) = delete;
  ReaderProcess& operator=(const ReaderProcess&) = delete;

  void kill() const { ::kill(pid_, SIGKILL); }

  // The wait status, or nothing if it is still running at `deadline`.
  std::optional<int> wait_until(Clock::time_point deadline) {
    for (auto pause = std::chrono::microseconds(50);; pause = std::min(2 * pause, kMaxPause)) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_ || (r < 0 && errno != EINTR)) {
        reaped_ = true;
        return status;
      }
      if (Clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(pause);
    }
  }
  int wait_blocking() {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    reaped_ = true;
    return status;
  }

 private:
  static constexpr std::chrono::microseconds kMaxPause{5000};
  pid_t pid_ = -1;
  bool reaped_ = false;
};

std::string signal_name(int signal) {
  const char* abbreviation = ::sigabbrev_np(signal);
  return abbreviation != nullptr ? fmt::format("SIG{}", abbreviation)
                                 : fmt::format("signal {}", signal);
}

// What an abnormal end of the reader means, for the message.
std::string fate(int status, const ReaderLimits& limits) {
  if (WIFEXITED(status) && WEXITSTATUS(status) == kReaderOutOfMemory)
    return fmt::format("exceeded its memory limit ({} MiB)", limits.memory_bytes / kMiB);
  if (WIFEXITED(status)) return fmt::format("failed (exit {})", WEXITSTATUS(status));
  const int signal = WTERMSIG(status);
  if (signal == SIGSYS)
    return "was stopped by its sandbox (SIGSYS: a forbidden system call)";
  if (signal == SIGXCPU || signal == SIGKILL)  // RLIMIT_CPU's soft and hard limits
    return fmt::format("did not finish within its {} s of CPU time ({})", limits.seconds,
                       signal_name(signal));
  return fmt::format("crashed ({})", signal_name(signal));
}

[[noreturn]] void fail(const std::string& path, const std::string& what,
                       const char* why = "the file is damaged or forged") {
  throw CheckpointError(fmt::format("{}: the checkpoint reader {}; {}", path, what, why));
}

std::vector<std::string> reader_arguments(const std::string& executable, const std::string& path,
                                          const ReaderLimits& limits) {
  return {executable, kReadCheckpointCommand, "--seconds", std::to_string(limits.seconds),
          "--memory-bytes", std::to_string(limits.memory_bytes), "--", path};
}

// The outcome of reading the answer: the answer, or why there is none.
struct Reading {
  std::optional<StreamAnswer> answer;
  std::exception_ptr failure;  // a malformed or truncated answer
  bool timed_out = false;
};

Reading read_answer(int fd, Clock::time_point deadline, const std::string& path,
                    std::int64_t file_bytes) {
  Reading reading;
  PipeSource source(fd, deadline, path);
  try {
    reading.answer = read_checkpoint_stream(source, path, file_bytes);
  } catch (const ReaderTimeout&) {
    reading.timed_out = true;
  } catch (...) {
    reading.failure = std::current_exception();
  }
  return reading;
}

// How the reader ended, or nothing if it had to be killed at the deadline.
std::optional<int> finish(ReaderProcess& child, const Reading& reading,
                          Clock::time_point deadline) {
  if (reading.timed_out) {
    child.kill();
    child.wait_blocking();
    return std::nullopt;
  }
  std::optional<int> status = child.wait_until(deadline);
  if (!status) child.kill();
  return status;
}

}  // namespace

ReaderLimits reader_limits(std::int64_t file_bytes) {
  ReaderLimits limits;
  limits.seconds = 10 + file_bytes / (10 * kMiB);
  if (const char* seconds = std::getenv("VT_CHECKPOINT_READER_SECONDS")) {
    const long long given = std::atoll(seconds);
    if (given > 0) limits.seconds = given;
  }
  limits.memory_bytes = 256 * kMiB + 2 * file_bytes;
  return limits;
}

VerifiedCheckpoint read_sandboxed(const std::string& executable, const std::string& path) {
  // The child reports a missing or unreadable file itself, as the
  // in-process reader does; its size only sets the limits.
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  const std::int64_t file_bytes = ec ? 0 : static_cast<std::int64_t>(size);
  const ReaderLimits limits = reader_limits(file_bytes);
  // The CPU limit kills a busy child first; the wall-clock deadline, one
  // that waits (or a machine too loaded to give it its CPU time).
  const Clock::time_point deadline = Clock::now() + std::chrono::seconds(2 * limits.seconds + 1);
  Pipe pipe;
  std::optional<ReaderProcess> child;
  try {
    child.emplace(reader_arguments(executable, path, limits), pipe.write);
  } catch (const std::system_error& e) {
    throw CheckpointError(fmt::format("{}: cannot start the checkpoint reader {}: {}", path,
                                      executable, e.code().message()));
  }
  pipe.close_write();  // so that the child's end is the only one: EOF when it exits
  Reading reading = read_answer(pipe.read, deadline, path, file_bytes);
  pipe.close_read();  // a child still writing gets SIGPIPE rather than blocking
  const std::optional<int> status = finish(*child, reading, deadline);
  if (!status)
    fail(path, fmt::format("did not finish within {} s", 2 * limits.seconds + 1),
         "the file is damaged or forged, or the machine too slow for it "
         "(VT_CHECKPOINT_READER_SECONDS sets the CPU time limit)");
  // A child that died while the parent refused its answer and stopped
  // reading: the refusal is the news.
  const bool broke_pipe = WIFSIGNALED(*status) && WTERMSIG(*status) == SIGPIPE;
  if (!(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) && !(broke_pipe && reading.failure))
    fail(path, fate(*status, limits));
  if (reading.failure) std::rethrow_exception(reading.failure);
  if (!reading.answer->checkpoint) throw CheckpointError(reading.answer->error);
  return std::move(*reading.answer->checkpoint);
}

}  // namespace vt
