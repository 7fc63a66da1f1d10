# A run: the loop that steps the protocol and writes its outputs, the
# summary, the fresh, resumed and forked experiment, and the modes
# measurement built on the fork.
vt_module(run
  DEPENDS checkpoint
  SOURCES
    experiment.cpp
    fault_injection.cpp
    modes.cpp
    observation.cpp
    run_loop.cpp
    run_outputs.cpp
    run_summary.cpp
    thread_tuner.cpp
)
