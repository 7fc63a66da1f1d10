# Checkpoints: the schema, writing, the sandboxed reader and its checks,
# the store of a run's checkpoints and their schedule.
vt_module(checkpoint
  DEPENDS io protocol
  LIBRARIES PRIVATE PkgConfig::SECCOMP
  SOURCES
    checkpoint.cpp
    checkpoint_checks.cpp
    checkpoint_reader_child.cpp
    checkpoint_sandbox.cpp
    checkpoint_schedule.cpp
    checkpoint_seal.cpp
    checkpoint_store.cpp
    checkpoint_stream.cpp
)
