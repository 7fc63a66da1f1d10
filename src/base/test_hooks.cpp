#include "base/test_hooks.hpp"

#include <chrono>
#include <cstdlib>
#include <thread>

namespace vt {

void delay_write_for_tests() {
  static const long delay_ms = [] {
    const char* text = std::getenv("VIBROTRIAX_TEST_WRITE_DELAY_MS");
    return text != nullptr ? std::strtol(text, nullptr, 10) : 0L;
  }();
  if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
}

}  // namespace vt
