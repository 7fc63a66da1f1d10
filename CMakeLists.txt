cmake_minimum_required(VERSION 3.20)
project(vibrotriax VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VIBROTRIAX_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(VIBROTRIAX_TESTS "Build the GoogleTest suite" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
# The sandboxed checkpoint reader's system-call filter (src/checkpoint/checkpoint_reader_child.cpp).
pkg_check_modules(SECCOMP REQUIRED IMPORTED_TARGET libseccomp)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)

set(VT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow)
# sqrt without errno lets the contact loops vectorise. No FMA contraction
# (GCC contracts by default even in ISO mode): a vector body and its scalar
# remainder could then round differently, and which elements fall in the
# remainder depends on the thread count. IEEE semantics otherwise untouched:
# no -ffast-math, so results are bitwise reproducible.
set(VT_MATH -fno-math-errno -ffp-contract=off)
set(VT_ARCH "")
if(VIBROTRIAX_NATIVE)
  set(VT_ARCH -march=native)
  # No hardware gathers: the contact loop reads ~10 scattered values per
  # slot (~20 without AVX-512), and on the AMD EPYC (Zen 4, Zen 5) machines
  # of perf/README.md scalar loads feeding vector arithmetic are faster than
  # vgather (perf/EXPERIMENTS.md) until the specimen outgrows the caches:
  # then the pair loop's second build has them (src/engine/CMakeLists.txt).
  # -mtune-ctrl is GCC's own; clang does not know it.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    list(APPEND VT_ARCH "-mtune-ctrl=^use_gather_2parts,^use_gather_4parts,^use_gather")
  endif()
endif()

# ---- Hardening: sanitizers and fuzzing (fuzz/README.md, scripts/sanitize.sh) ----
# VIBROTRIAX_SANITIZE: AddressSanitizer + UndefinedBehaviorSanitizer on the
# library, the CLI and the tests (GCC or clang). Any UB report aborts.
# VIBROTRIAX_FUZZ: libFuzzer targets under fuzz/ (clang only); the library is
# instrumented for coverage and built with ASan + UBSan as well.
# Both build without -march=native (GCC's -mtune-ctrl is unknown to clang,
# and a sanitized build is for finding bugs, not for speed).
option(VIBROTRIAX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VIBROTRIAX_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang)" OFF)
set(VT_SANITIZE_FLAGS "")
if(VIBROTRIAX_SANITIZE OR VIBROTRIAX_FUZZ)
  set(VT_ARCH "")
  set(VT_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                        -fno-omit-frame-pointer -g)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # The instrumentation keeps clang from vectorising the `omp simd` loops,
    # which it reports as a warning; irrelevant in a bug-finding build.
    list(APPEND VT_SANITIZE_FLAGS -Wno-pass-failed)
  endif()
endif()
if(VIBROTRIAX_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "VIBROTRIAX_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "-DCMAKE_C_COMPILER=clang (see fuzz/README.md)")
endif()
# ---- end of the hardening options (targets at the end of this file) -------

# ---- The modules of src/ (docs/architecture.md) ----------------------------
# What every module, the CLI and the tests are compiled with.
add_library(vt_build_flags INTERFACE)
target_compile_options(vt_build_flags INTERFACE ${VT_WARNINGS} ${VT_MATH} ${VT_ARCH})
target_compile_definitions(vt_build_flags INTERFACE
  VIBROTRIAX_VERSION="${PROJECT_VERSION}"
  VIBROTRIAX_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
# Headers are included by their module's folder: "engine/simulation.hpp".
target_include_directories(vt_build_flags INTERFACE ${CMAKE_SOURCE_DIR}/src)
if(VT_SANITIZE_FLAGS)
  # Hardening (see above): the CLI and the tests get them too.
  target_compile_options(vt_build_flags INTERFACE ${VT_SANITIZE_FLAGS})
  target_link_options(vt_build_flags INTERFACE ${VT_SANITIZE_FLAGS})
endif()
add_library(vt_hdf5 INTERFACE)
target_include_directories(vt_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(vt_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
# Conversions that may change a value or its sign, on the modules and the
# CLI (not on the tests, which reinterpret bits on purpose).
set(VT_CONVERSION_WARNINGS -Wconversion -Wsign-conversion)

# vt_module(NAME [PROGRAM EXECUTABLE] DEPENDS MODULE... LIBRARIES LIB... SOURCES FILE...):
# module NAME of src/NAME/, a static library vt_NAME (or, with PROGRAM, that
# executable) of its sources, linking the modules it may include. The
# DEPENDS lists are the layer picture: scripts/layer-check.py reads them and
# refuses an include that points up a layer.
function(vt_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "PROGRAM" "DEPENDS;LIBRARIES;SOURCES")
  list(TRANSFORM arg_DEPENDS PREPEND vt_ OUTPUT_VARIABLE modules)
  if(arg_PROGRAM)
    set(target ${arg_PROGRAM})
    add_executable(${target} ${arg_SOURCES})
    # build/vibrotriax, where the scripts and users find it.
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
    target_link_libraries(${target} PRIVATE vt_build_flags ${modules} ${arg_LIBRARIES})
  else()
    set(target vt_${name})
    add_library(${target} STATIC ${arg_SOURCES})
    target_link_libraries(${target} PUBLIC vt_build_flags ${modules} ${arg_LIBRARIES})
    if(VIBROTRIAX_FUZZ)
      target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
    endif()
  endif()
  target_compile_options(${target} PRIVATE ${VT_CONVERSION_WARNINGS})
endfunction()

# The source revision (git describe), regenerated at every build: the bench
# cache is keyed by it, since a point A prepared by other code may be another
# state (src/bench/bench_cache.cpp).
set(VT_REVISION_HEADER ${CMAKE_BINARY_DIR}/generated/vibrotriax/source_revision.hpp)
add_custom_target(vt_source_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${VT_REVISION_HEADER}
          -P ${CMAKE_SOURCE_DIR}/scripts/source_revision.cmake
  BYPRODUCTS ${VT_REVISION_HEADER}
  COMMENT "source revision")

foreach(module base engine io config setup observe protocol checkpoint run study bench cli)
  add_subdirectory(src/${module})
endforeach()
# Every module, for the tests, the fuzz targets and the benchmarks.
add_library(vibrotriax_core INTERFACE)
target_link_libraries(vibrotriax_core INTERFACE vt_study vt_bench)

if(VIBROTRIAX_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One executable per kind of test (tests/<kind>/), each test labelled with
  # its kind: unit (one piece against an oracle or a closed form), physics
  # (short runs against the physics), cli (the real binary end to end),
  # robustness (damaged input, faults, mutations). The suites in
  # VT_SLOW_SUITES (whole experiments, long compactions) are labelled
  # <kind>-slow instead (one label: list-valued properties do not survive
  # test discovery), so that `-L physics` still selects them and `-LE slow`
  # leaves them out, as `scripts/test.sh --fast` does (with the cli kind).
  set(VT_SLOW_SUITES ReferenceExperiment Compaction Determinism Modes)
  list(TRANSFORM VT_SLOW_SUITES APPEND ".*" OUTPUT_VARIABLE vt_slow_filters)
  list(JOIN vt_slow_filters ":" vt_slow_filter)
  # For running a test executable by hand without them (scripts/sanitize.sh).
  file(WRITE ${CMAKE_BINARY_DIR}/slow-suites.gtest-filter "${vt_slow_filter}\n")
  # The kinds, and the folder of each: yade's and lammps's tests
  # (tests/external/yade/, tests/external/lammps/) run the real Yade and
  # LAMMPS, as those of tests/external/paraview and slurm below run ParaView
  # and Slurm.
  foreach(kind unit physics cli robustness yade lammps)
    set(vt_kind_dir tests/${kind})
    if(kind STREQUAL "yade" OR kind STREQUAL "lammps")
      set(vt_kind_dir tests/external/${kind})
    endif()
    file(GLOB vt_kind_sources CONFIGURE_DEPENDS ${vt_kind_dir}/*.cpp)
    set(target vibrotriax_${kind}_tests)
    add_executable(${target} ${vt_kind_sources} tests/support/test_main.cpp)
    target_link_libraries(${target} PRIVATE vibrotriax_core GTest::gtest)
    target_include_directories(${target} PRIVATE tests/support)
    target_compile_definitions(${target} PRIVATE
      VT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" VT_CLI_PATH="$<TARGET_FILE:vibrotriax>")
    add_dependencies(${target} vibrotriax)
    # The waiting policy is the binaries' own (tests/support/test_main.cpp).
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${vt_slow_filter}"
                         PROPERTIES TIMEOUT 600 LABELS ${kind})
    foreach(suite ${VT_SLOW_SUITES})
      gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "${suite}.*"
                           PROPERTIES TIMEOUT 600 LABELS ${kind}-slow)
    endforeach()
  endforeach()
  # The pair loop's prefetches (src/engine/detail/pair_loop.hpp) change no result, so no
  # test of behaviour sees them; GCC once dropped them all without a word
  # (it deletes calls to functions it finds pure). So the library's code is
  # checked for them: each build of the loop has at least ten, so at least
  # 20 in all (38 with GCC 12, which makes two copies per build).
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    add_test(NAME Build.PairLoopKeepsItsPrefetches
             COMMAND bash -c "n=$(objdump -d \"$<TARGET_FILE:vt_engine>\" | grep -c prefetcht0); echo \"$n prefetch instructions\"; ((n >= 20))")
    set_tests_properties(Build.PairLoopKeepsItsPrefetches PROPERTIES LABELS unit)
  endif()
  # The figures' scripts on synthetic directories of every kind (Python).
  find_program(VT_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  add_test(NAME PlotScripts.SyntheticRunsSweepsAndStudies
           COMMAND ${VT_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/cli/test_plot_synthetic.py)
  set_tests_properties(PlotScripts.SyntheticRunsSweepsAndStudies PROPERTIES LABELS cli TIMEOUT 600)
  # The collapse ranking of the study report on sweeps whose controlling
  # variable is known (Python).
  add_test(NAME StudyReport.CollapseRanksTheControllingVariableFirst
           COMMAND ${VT_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/cli/test_collapse.py)
  set_tests_properties(StudyReport.CollapseRanksTheControllingVariableFirst PROPERTIES LABELS cli)
  add_test(NAME StudyReport.ModulusCurvesFitTheCurveTheirCasesFollow
           COMMAND ${VT_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/cli/test_modulus.py)
  set_tests_properties(StudyReport.ModulusCurvesFitTheCurveTheirCasesFollow PROPERTIES LABELS cli)
  # The lane counts behind README's judgement of cluster pairs (perf/).
  add_test(NAME PerfScripts.ClusterPairLanesCountedByHand
           COMMAND ${VT_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/cli/test_cluster_pairs.py)
  set_tests_properties(PerfScripts.ClusterPairLanesCountedByHand PROPERTIES LABELS cli)
  # The real programs our users run, each under a label of its own, so that
  # scripts/test.sh can say which one is missing (CI installs them all
  # first: .ci/run). Each test fails, never skips, without its program.
  add_test(NAME External.ParaViewOpensEverySnapshotAsTheHdf5Says
           COMMAND ${CMAKE_SOURCE_DIR}/tests/external/paraview/paraview_test.sh)
  add_test(NAME External.SlurmArraySweepCancelAndResume
           COMMAND bash -c "${CMAKE_SOURCE_DIR}/scripts/slurm/local-cluster.sh && ${CMAKE_SOURCE_DIR}/tests/external/slurm/slurm_sweep_test.sh")
  set_tests_properties(External.ParaViewOpensEverySnapshotAsTheHdf5Says PROPERTIES LABELS paraview TIMEOUT 600)
  set_tests_properties(External.SlurmArraySweepCancelAndResume PROPERTIES LABELS slurm TIMEOUT 900
                       RUN_SERIAL TRUE)
  foreach(t External.ParaViewOpensEverySnapshotAsTheHdf5Says External.SlurmArraySweepCancelAndResume)
    set_tests_properties(${t} PROPERTIES ENVIRONMENT "VIBROTRIAX=$<TARGET_FILE:vibrotriax>")
  endforeach()
endif()

# ---- Performance harness (perf/README.md) ---------------------------------
option(VIBROTRIAX_BENCHMARKS "Build the Google Benchmark microbenchmarks (perf/)" OFF)
option(VIBROTRIAX_SCALAR "Turn off all auto-vectorisation: the scalar baseline of perf/run.sh" OFF)
if(VIBROTRIAX_SCALAR)
  # -fno-tree-vectorize alone is not enough: GCC still vectorises the
  # `omp simd` loops unless -fno-tree-loop-vectorize is given explicitly.
  target_compile_options(vt_build_flags INTERFACE -fno-tree-loop-vectorize -fno-tree-slp-vectorize)
  # Scalar FMA (the force sum's std::fma), so that the baseline does not pay
  # for a libm call where the SIMD build has one instruction.
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    target_compile_options(vt_build_flags INTERFACE -mfma)
  endif()
  target_compile_definitions(vt_build_flags INTERFACE VIBROTRIAX_SCALAR)
endif()
if(VIBROTRIAX_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(vibrotriax_micro perf/micro_benchmarks.cpp)
  target_link_libraries(vibrotriax_micro PRIVATE vibrotriax_core benchmark::benchmark)
  # What reading a checkpoint costs, in-process and sandboxed (perf/README.md).
  add_executable(vibrotriax_read_cost perf/checkpoint_read_cost.cpp)
  target_link_libraries(vibrotriax_read_cost PRIVATE vibrotriax_core)
endif()
# ---- end of the performance harness ---------------------------------------

# ---- Sanitizer build of the tests, and fuzz targets (fuzz/README.md) -------
if(VIBROTRIAX_SANITIZE AND VIBROTRIAX_TESTS AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 with -fsanitize=address warns "may be used uninitialized" inside
  # libstdc++'s <regex> (std::function in _StateT), a known false positive.
  foreach(kind unit physics cli robustness yade lammps)
    target_compile_options(vibrotriax_${kind}_tests PRIVATE -Wno-maybe-uninitialized)
  endforeach()
endif()
if(VIBROTRIAX_FUZZ)
  foreach(target fuzz_config fuzz_checkpoint)
    add_executable(${target} fuzz/${target}.cpp)
    target_link_libraries(${target} PRIVATE vibrotriax_core)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
  # Writes small real checkpoints for the seed corpus (fuzz/make_corpus.sh).
  add_executable(fuzz_make_checkpoints fuzz/make_checkpoints.cpp)
  target_link_libraries(fuzz_make_checkpoints PRIVATE vibrotriax_core)
endif()
# ---- end of the sanitizer tests and fuzz targets ---------------------------
