// The workloads of `vibrotriax bench`: the simple-cubic lattice at any N
// (lattice_pack.hpp), and the reference specimen vibrating from point A, with
// point A from the cache, prepared, or from a run's checkpoint
// (bench_cache.hpp). Bad input throws std::invalid_argument.
#pragma once

#include "bench/bench_args.hpp"
#include "bench/bench_result.hpp"

namespace vt::cli {

BenchResult bench_lattice(const BenchArgs& args);
BenchResult bench_reference(const BenchArgs& args);

}  // namespace vt::cli
