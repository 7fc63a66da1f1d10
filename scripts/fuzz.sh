#!/usr/bin/env bash
# Builds the libFuzzer targets with clang into build-fuzz/ and runs each for
# SECONDS (default 60) on its seed corpus (fuzz/make_corpus.sh). Crashes,
# sanitizer reports and inputs that time out are written to
# build-fuzz/artifacts/<target>/ and make the script exit non-zero.
#   scripts/fuzz.sh [SECONDS] [TARGET...]      TARGET: fuzz_config fuzz_checkpoint
# See fuzz/README.md.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(fuzz_config fuzz_checkpoint)
build=${BUILD_DIR:-build-fuzz}
jobs=${JOBS:-2}

./scripts/install-deps.sh
need=()
for p in clang libclang-rt-14-dev libomp-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if ((${#need[@]})); then
  echo "fuzz: installing ${need[*]}"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

cmake -S . -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVIBROTRIAX_FUZZ=ON -DVIBROTRIAX_TESTS=OFF >/dev/null
# vibrotriax: the sandboxed checkpoint reader of fuzz_checkpoint's forged mode.
cmake --build "$build" -j"$jobs" --target "${targets[@]}" fuzz_make_checkpoints vibrotriax
[[ -d fuzz/corpus/checkpoint ]] || ./fuzz/make_corpus.sh "$build"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export OMP_NUM_THREADS=1
status=0
for t in "${targets[@]}"; do
  corpus=fuzz/corpus/${t#fuzz_}
  work=$build/corpus/${t#fuzz_}      # grows; the seed corpus stays as it is
  artifacts=$build/artifacts/$t
  mkdir -p "$work" "$artifacts"
  dict=()
  [[ -f fuzz/$t.dict ]] && dict=(-dict="fuzz/$t.dict")
  echo "fuzz: $t for $seconds s"
  "$build/$t" "$work" "$corpus" "${dict[@]}" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=4096 -max_len=$([[ $t == fuzz_config ]] && echo 8192 || echo 300000) \
    -artifact_prefix="$artifacts/" -print_final_stats=1 2>"$build/$t.log" || status=1
  tail -n 25 "$build/$t.log" | grep -E "stat::|Done|ERROR|SUMMARY|artifact" || true
done
if ((status)); then
  echo "fuzz: FAILED: see $build/*.log and $build/artifacts/" >&2
fi
exit "$status"
