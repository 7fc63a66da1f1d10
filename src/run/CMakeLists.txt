# A run: the loop that steps the protocol and writes its outputs, the
# summary, and the fresh, resumed and forked experiment.
vt_module(run
  DEPENDS checkpoint
  SOURCES
    experiment.cpp
    fault_injection.cpp
    observation.cpp
    run_loop.cpp
    run_outputs.cpp
    run_summary.cpp
    thread_tuner.cpp
)
