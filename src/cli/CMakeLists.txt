# The command line: one file per command, and what commands share.
vt_module(cli PROGRAM vibrotriax
  DEPENDS study bench
  SOURCES
    bench_command.cpp
    info_command.cpp
    inspect_command.cpp
    keys_command.cpp
    main.cpp
    modes_command.cpp
    plot_command.cpp
    python_scripts.cpp
    read_checkpoint_command.cpp
    resume_command.cpp
    run_command.cpp
    run_session.cpp
    study_command.cpp
    sweep_collect_command.cpp
    sweep_command.cpp
    sweep_scheduler.cpp
)
target_include_directories(vibrotriax SYSTEM PRIVATE ${CLI11_INCLUDE_DIR})
