// libFuzzer target: vt::parse_config and the specimen's checks on arbitrary
// text must either return a config that passes vt::validate() and reads back
// equal from its own TOML, or throw vt::ConfigError naming the source.
// Anything else (another exception, a crash, a sanitizer report, a hang) is
// a bug.
//
// The first byte, if it is '\x01', splits the rest at the first '\n' into an
// override (`--set` text) and the TOML text, so that overrides are fuzzed too.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "setup/specimen_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  if (!text.empty() && text[0] == '\x01') {
    const auto newline = text.find('\n');
    overrides.push_back(text.substr(1, newline == std::string::npos ? std::string::npos : newline - 1));
    text = newline == std::string::npos ? std::string() : text.substr(newline + 1);
  }
  try {
    const vt::Config config = vt::parse_config(text, "fuzz", overrides);
    vt::check_specimen(config, vt::SpecimenFiles::to_read, "fuzz");  // as a run reads it
    vt::validate(config);  // a parsed config is a valid one
    const vt::Config again = vt::parse_config(vt::to_toml(config), "fuzz-roundtrip");
    if (!(again == config)) {
      std::fprintf(stderr, "fuzz_config: to_toml does not read back equal\n%s\n",
                   vt::to_toml(config).c_str());
      std::abort();
    }
  } catch (const vt::ConfigError& e) {
    const std::string message = e.what();
    // Cross-field checks of validate() name the keys but not the source
    // (reported separately); every other message names it.
    static const auto keys = vt::key_values(vt::Config{});
    bool names_a_key = false;
    for (const auto& [key, value] : keys) names_a_key = names_a_key || message.find(key) != std::string::npos;
    if (message.find("fuzz") == std::string::npos && message.find("--set") == std::string::npos &&
        !names_a_key) {
      std::fprintf(stderr, "fuzz_config: message names neither source nor key: %s\n",
                   message.c_str());
      std::abort();
    }
  }
  // Any other exception escapes: libFuzzer reports it as a crash.
  return 0;
}
