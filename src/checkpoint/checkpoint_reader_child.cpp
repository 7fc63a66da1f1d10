// The child's side of the sandboxed checkpoint reader (checkpoint_sandbox.hpp):
// header and checksum, limits, the HDF5 file opened, the seccomp filter,
// then HDF5 parses and the answer goes to stdout.
#include <fcntl.h>
#include <linux/futex.h>
#include <seccomp.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "checkpoint/checkpoint_sandbox.hpp"
#include "checkpoint/detail/checkpoint_stream.hpp"

// AddressSanitizer reserves terabytes of address space for its shadow
// memory, and at a report it opens files (log_path, /proc/self/maps) and
// may start a symbolizer: neither RLIMIT_AS nor the seccomp filter can be
// had with it. Sanitized builds (scripts/sanitize.sh, fuzz/) therefore run
// the reader in a child with the other limits but without these two; the
// tests that prove them skip there, saying so.
#if defined(__SANITIZE_ADDRESS__)
#define VT_READER_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VT_READER_SANITIZED 1
#endif
#endif
#ifndef VT_READER_SANITIZED
#define VT_READER_SANITIZED 0
#endif

namespace vt {

namespace {

// stdout, written with write(2) only (the sandbox allows nothing else), the
// small records gathered into fewer writes.
class StdoutSink : public ByteSink {
 public:
  void write(const void* data, std::size_t n) override {
    if (buffer_.size() + n > kBufferBytes) flush();
    if (n >= kBufferBytes) return write_all(data, n);
    const auto* bytes = static_cast<const char*>(data);
    buffer_.insert(buffer_.end(), bytes, bytes + n);
  }
  void flush() {
    write_all(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

 private:
  static constexpr std::size_t kBufferBytes = 1 << 16;
  static void write_all(const void* data, std::size_t n) {
    const auto* at = static_cast<const char*>(data);
    while (n > 0) {
      const ssize_t done = ::write(STDOUT_FILENO, at, n);
      if (done < 0 && errno == EINTR) continue;
      if (done <= 0) std::_Exit(1);  // the parent is gone
      at += done;
      n -= static_cast<std::size_t>(done);
    }
  }
  std::vector<char> buffer_;
};

void set_limit(int resource, rlim_t soft, rlim_t hard) {
  const rlimit limit{soft, hard};
  if (::setrlimit(resource, &limit) != 0)
    throw std::runtime_error(fmt::format("cannot set a limit: {}", std::strerror(errno)));
}

// Before HDF5 sees a byte of the file. The hard CPU limit, a second after
// the soft one, kills a child that ignores SIGXCPU.
void apply_limits(const ReaderLimits& limits) {
  set_limit(RLIMIT_CORE, 0, 0);
  set_limit(RLIMIT_FSIZE, 0, 0);   // no file written (stdout is a pipe)
  set_limit(RLIMIT_NOFILE, 8, 8);  // stdin, stdout, stderr and the checkpoint
  const auto seconds = static_cast<rlim_t>(limits.seconds);
  set_limit(RLIMIT_CPU, seconds, seconds + 1);
  if (!VT_READER_SANITIZED) {
    const auto bytes = static_cast<rlim_t>(limits.memory_bytes);
    set_limit(RLIMIT_AS, bytes, bytes);
  }
}

void allow(scmp_filter_ctx filter, int call) {
  if (seccomp_rule_add(filter, SCMP_ACT_ALLOW, call, 0) != 0)
    throw std::runtime_error("cannot build the seccomp filter");
}

// Conditions on a call's arguments (libseccomp's SCMP_A* macros are C
// compound literals).
scmp_arg_cmp argument_is(unsigned argument, scmp_datum_t value) {
  return {argument, SCMP_CMP_EQ, value, 0};
}
scmp_arg_cmp argument_lacks(unsigned argument, scmp_datum_t bits) {
  return {argument, SCMP_CMP_MASKED_EQ, bits, 0};
}

template <class... Conditions>
void allow_if(scmp_filter_ctx filter, int call, Conditions... conditions) {
  if (seccomp_rule_add(filter, SCMP_ACT_ALLOW, call, sizeof...(Conditions), conditions...) != 0)
    throw std::runtime_error("cannot build the seccomp filter");
}

// What HDF5 needs to read a file it has open, malloc needs to manage
// memory, and the child needs to answer and end (found with strace on
// real and forged checkpoints of 200 to 10^6 particles). Any other system
// call kills the process (SIGSYS): no open, no socket, no exec, no signal
// to another process, no thread.
void add_allowed_calls(scmp_filter_ctx f) {
  // HDF5's sec2 driver on the open file; close at H5Fclose.
  for (const int call : {SCMP_SYS(pread64), SCMP_SYS(read), SCMP_SYS(close)}) allow(f, call);
  // malloc and free: the heap, and large blocks mapped on their own; never
  // an executable page.
  for (const int call : {SCMP_SYS(brk), SCMP_SYS(munmap), SCMP_SYS(mremap), SCMP_SYS(madvise)})
    allow(f, call);
  allow_if(f, SCMP_SYS(mmap), argument_lacks(2, PROT_EXEC));
  allow_if(f, SCMP_SYS(mprotect), argument_lacks(2, PROT_EXEC));
  // The answer on stdout; glibc's and libstdc++'s last words (a corrupted
  // heap, an uncaught exception) on stderr, which is /dev/null.
  for (const int fd : {STDOUT_FILENO, STDERR_FILENO}) {
    allow_if(f, SCMP_SYS(write), argument_is(0, static_cast<scmp_datum_t>(fd)));
    allow_if(f, SCMP_SYS(writev), argument_is(0, static_cast<scmp_datum_t>(fd)));
  }
  // The first exception thrown completes a pthread_once in the unwinder,
  // which wakes its waiters; waiting is not allowed (nothing else runs).
  allow_if(f, SCMP_SYS(futex),
           argument_is(1, static_cast<scmp_datum_t>(FUTEX_WAKE | FUTEX_PRIVATE_FLAG)));
  // The end: exit, and abort() raising SIGABRT on itself (so that a crash
  // is reported as one, not as a forbidden call).
  for (const int call : {SCMP_SYS(exit_group), SCMP_SYS(exit), SCMP_SYS(rt_sigreturn),
                         SCMP_SYS(rt_sigprocmask), SCMP_SYS(getpid)})
    allow(f, call);
  const auto self = static_cast<scmp_datum_t>(::getpid());
  allow_if(f, SCMP_SYS(tgkill), argument_is(0, self),
           argument_is(2, static_cast<scmp_datum_t>(SIGABRT)));
}

// From here on the process can only read what it has open.
void enter_sandbox() {
  if (VT_READER_SANITIZED) return;
  const std::unique_ptr<void, void (*)(scmp_filter_ctx)> filter(
      seccomp_init(SCMP_ACT_KILL_PROCESS), seccomp_release);
  if (filter == nullptr) throw std::runtime_error("cannot build the seccomp filter");
  add_allowed_calls(filter.get());
  if (seccomp_load(filter.get()) != 0)
    throw std::runtime_error("cannot install the seccomp filter");
}

// An answer whose second record claims 2^60 values: the parent must refuse
// it before allocating anything for it.
[[noreturn]] void garbled_answer() {
  std::string bytes;
  const auto record = [&](std::string_view name, char type, std::uint64_t count) {
    bytes += static_cast<char>(name.size());
    bytes += name;
    bytes += type;
    bytes.append(reinterpret_cast<const char*>(&count), sizeof count);
  };
  record("answer", 5, 10);
  bytes += "checkpoint";
  record("header/format", 2, std::uint64_t{1} << 60);
  StdoutSink out;
  out.write(bytes.data(), bytes.size());
  out.flush();
  std::_Exit(0);
}

const char* self_test() { return std::getenv("VT_READER_SELF_TEST"); }

// Before the filter: the hook's crash is to be a plain one, also under a
// sanitizer, whose own handler would report it as a finding.
void prepare_self_test() {
  if (self_test() != nullptr && std::string_view(self_test()) == "segv")
    std::signal(SIGSEGV, SIG_DFL);
}

// A test hook (tests/robustness/test_checkpoint_sandbox.cpp), honoured by
// the child only, after the filter: VT_READER_SELF_TEST=segv crashes,
// hang loops, alloc allocates past any memory limit, open tries to open a
// file, garbage answers with an absurd size. Each must end in a CheckpointError of the parent naming the file.
void run_self_test() {
  if (self_test() == nullptr) return;
  const std::string_view what = self_test();
  if (what == "segv") {
    void* page = ::mmap(nullptr, 4096, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    *static_cast<volatile char*>(page) = 1;
  } else if (what == "hang") {
    volatile std::uint64_t spins = 0;
    for (;;) spins = static_cast<std::uint64_t>(spins) + 1;
  } else if (what == "alloc") {
    // 16 GiB of address space at most, in untouched blocks: no real memory.
    std::vector<std::unique_ptr<char[]>> blocks;
    blocks.reserve(1024);
    for (int k = 0; k < 1024; ++k) blocks.emplace_back(new char[std::size_t{16} << 20]);
    std::_Exit(99);  // the limit did not bite
  } else if (what == "garbage") {
    garbled_answer();
  } else if (what == "open") {
    ::open("/etc/hostname", O_RDONLY);
    std::_Exit(98);  // the filter did not bite
  }
}

}  // namespace

int serve_checkpoint_read(const std::string& path, const ReaderLimits& limits) {
  // Nothing of the parent's: the sweep's lock, an open results.h5.
  ::close_range(3, ~0U, 0);
  StdoutSink out;
  try {
    const SealedHeader header = verify_sealed(path);  // no HDF5 before this
    const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
    apply_limits(limits);
    const h5::File file = open_checkpoint_file(path);
    prepare_self_test();
    enter_sandbox();
    run_self_test();
    VerifiedCheckpoint v = read_opened(file, header, bytes);
    write_checkpoint_stream(out, v);
  } catch (const std::bad_alloc&) {
    return kReaderOutOfMemory;
  } catch (const CheckpointError& e) {
    write_error_stream(out, e.what());
  } catch (const std::exception& e) {
    write_error_stream(out, fmt::format("{}: cannot read the checkpoint: {}", path, e.what()));
  }
  out.flush();
  return 0;
}

}  // namespace vt
