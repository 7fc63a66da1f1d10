# The benchmark workloads, their harness and results, and the cache of
# the reference's point A.
vt_module(bench
  DEPENDS run
  SOURCES
    bench_cache.cpp
    bench_harness.cpp
    bench_result.cpp
    bench_workloads.cpp
)
# The source revision keys the cache of point A (bench_cache.cpp).
add_dependencies(vt_bench vt_source_revision)
target_include_directories(vt_bench PRIVATE ${CMAKE_BINARY_DIR}/generated)
