// The pool of child processes that sweeps and studies run their cases in
// (base/process_pool.hpp): each child's exit status reaches its own tag,
// and a child the pool did not start is never reaped by it.
#include "base/process_pool.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <map>
#include <string>

#include "files.hpp"

namespace {

using namespace std::chrono_literals;

// Reaps until the pool is empty (at most `seconds`), collecting tag -> code.
std::map<int, int> reap_all(vt::ProcessPool& pool, double seconds = 20.0) {
  std::map<int, int> codes;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!pool.empty() && std::chrono::steady_clock::now() < until)
    if (const auto ended = pool.reap(10ms)) codes[ended->tag] = ended->code;
  return codes;
}

TEST(ProcessPool, ReportsEachChildsExitStatusUnderItsTag) {
  const vt_test::ScratchDir dir;
  vt::ProcessPool pool(3);
  pool.launch({"/bin/sh", "-c", "exit 0"}, dir.file("a.log"), 7);
  pool.launch({"/bin/sh", "-c", "echo to the log; exit 3"}, dir.file("b.log"), 8);
  pool.launch({"/bin/sh", "-c", "kill -TERM $$"}, dir.file("c.log"), 9);
  EXPECT_TRUE(pool.full());
  const std::map<int, int> codes = reap_all(pool);
  EXPECT_EQ(codes, (std::map<int, int>{{7, 0}, {8, 3}, {9, 128 + SIGTERM}}));
  EXPECT_EQ(vt_test::read_file(dir.file("b.log")), "to the log\n");
}

TEST(ProcessPool, LeavesAChildItDidNotStartToItsParent) {
  const vt_test::ScratchDir dir;
  // A child of this process that the pool knows nothing of, ending first.
  const pid_t other = ::fork();
  ASSERT_GE(other, 0);
  if (other == 0) ::_exit(42);
  vt::ProcessPool pool(1);
  pool.launch({"/bin/sh", "-c", "sleep 0.3; exit 5"}, dir.file("pool.log"), 1);
  EXPECT_EQ(reap_all(pool), (std::map<int, int>{{1, 5}}));
  // The other child's status is still there for whoever started it.
  int status = 0;
  ASSERT_EQ(::waitpid(other, &status, 0), other) << "the pool reaped a child it did not start";
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 42);
}

}  // namespace
