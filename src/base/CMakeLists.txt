# The building blocks every module may use: aligned arrays, limits, the
# static share of a loop per thread, the stop signal, the progress line, the
# test hooks.
vt_module(base
  LIBRARIES OpenMP::OpenMP_CXX fmt::fmt
  SOURCES
    process_pool.cpp
    progress.cpp
    stop_signal.cpp
    test_hooks.cpp
    thread_budget.cpp
    wait_policy.cpp
)
