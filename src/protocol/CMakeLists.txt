# The test program: compaction, shear, vibration as a state machine, the
# point each key matters from (forking), and what a run records.
vt_module(protocol
  DEPENDS setup observe
  SOURCES
    fork_points.cpp
    protocol.cpp
)
