// The main of every test executable: the waiting policy the CLI runs with
// (base/wait_policy.hpp), set before OpenMP starts, so that tests running
// more threads than the machine has cores do not crawl, and so that no test
// needs to set it; then GoogleTest.
#include <gtest/gtest.h>

#include "base/wait_policy.hpp"

int main(int argc, char** argv) {
  vt::settle_wait_policy(argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
