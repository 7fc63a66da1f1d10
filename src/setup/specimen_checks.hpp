// The checks of a config that only its specimen can answer: the files it is
// built from can be read, a random cloud fits its cell, and the bins and the
// run's length stay within the limits of base/limits.hpp. Each names the
// keys involved and, where known, the config's file.
#pragma once

#include <string>
#include <vector>

#include "config/config.hpp"

namespace vt {

// Whether the specimen is still to be built from the config's files
// (particles.initial_file, particles.gradation_file), which must then be
// readable, or was built already (a config saved with a run's outputs,
// whose files need not exist any more).
enum class SpecimenFiles { to_read, read_already };

// Throws ConfigError; `source` (the config's file) begins the messages.
void check_specimen(const Config& config, SpecimenFiles files, const std::string& source = "");

// load_config, then check_specimen: the config of a run about to build its
// specimen.
Config load_run_config(const std::string& path, const std::vector<std::string>& overrides = {});

// parse_config, then check_specimen of a specimen built already: a config
// stored with a run's outputs (results, checkpoints).
Config parse_saved_config(const std::string& toml_text, const std::string& source_name,
                          const std::vector<std::string>& overrides = {});

}  // namespace vt
