# Sweeps and studies: sweep files, their cases and layout, running a
# case, collecting results, the study of several sweeps.
vt_module(study
  DEPENDS run
  SOURCES
    single_table.cpp
    study.cpp
    sweep.cpp
    sweep_collect.cpp
    sweep_file.cpp
    sweep_layout.cpp
    sweep_run.cpp
)
