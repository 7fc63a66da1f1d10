# The run configuration: its keys (the registry), reading, overrides and
# the checks of keys against each other.
vt_module(config
  DEPENDS base
  LIBRARIES PkgConfig::TOMLPP
  SOURCES
    config.cpp
    config_checks.cpp
    config_text.cpp
    test_program.cpp
)
