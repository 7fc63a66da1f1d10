#include "base/wait_policy.hpp"

#include <limits.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include <fmt/format.h>

namespace vt {

namespace {

constexpr const char* kOurs = "VIBROTRIAX_WAIT_POLICY";

bool is_set(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0';
}

}  // namespace

void settle_wait_policy(char** argv) {
  if (is_set("OMP_WAIT_POLICY") || is_set("GOMP_SPINCOUNT")) return;
  // The binary's own path: /proc/self/exe as it resolves (readlink, which
  // also names the program under valgrind, where the link itself would be
  // valgrind's).
  char self[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return;
  self[n] = '\0';
  ::setenv("GOMP_SPINCOUNT", std::to_string(kSpinCount).c_str(), 1);
  ::setenv(kOurs, "default", 1);
  ::execv(self, argv);
  // The exec failed: run on with libgomp's default, and say nothing of ours.
  ::unsetenv("GOMP_SPINCOUNT");
  ::unsetenv(kOurs);
}

std::string wait_policy_description() {
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  const char* spin = std::getenv("GOMP_SPINCOUNT");
  if (is_set(kOurs) && spin != nullptr && spin == std::to_string(kSpinCount))
    return fmt::format("spin {} then sleep (vibrotriax's default)", spin);
  std::string text;
  if (policy != nullptr && *policy != '\0') text = fmt::format("OMP_WAIT_POLICY={}", policy);
  if (spin != nullptr && *spin != '\0')
    text += fmt::format("{}GOMP_SPINCOUNT={}", text.empty() ? "" : ", ", spin);
  return text.empty() ? "libgomp's default (spin 300000 then sleep)" : text + " (the environment)";
}

}  // namespace vt
