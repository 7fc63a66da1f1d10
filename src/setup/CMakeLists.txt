# The specimen of a config: grain sizes, packings, the lattice, the
# simulation built from a config, and the checks only the specimen can answer.
vt_module(setup
  DEPENDS config engine
  SOURCES
    grain_sizes.cpp
    lattice_pack.cpp
    packing.cpp
    specimen.cpp
    specimen_checks.cpp
)
