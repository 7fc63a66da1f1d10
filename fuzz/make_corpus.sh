#!/usr/bin/env bash
# Seed corpora for the fuzz targets, from real inputs:
#   fuzz/corpus/config/      configs/*.toml, plus the same with a --set line
#   fuzz/corpus/checkpoint/  six small checkpoints written by
#                            fuzz_make_checkpoints (8 and 30 spheres, at steps
#                            1, 50 and 400), each twice: with mode byte 0x00
#                            (written as is) and 0x01 (header resealed after
#                            mutation); see fuzz_checkpoint.cpp.
# Usage: fuzz/make_corpus.sh BUILD_DIR   (a -DVIBROTRIAX_FUZZ=ON build)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-fuzz}
corpus=fuzz/corpus
rm -rf "$corpus/config" "$corpus/checkpoint"
mkdir -p "$corpus/config" "$corpus/checkpoint"
for f in configs/*.toml; do
  name=$(basename "$f" .toml)
  cp "$f" "$corpus/config/$name.toml"
  # Mode '\x01': the first line is a --set override (fuzz_config.cpp).
  { printf '\001vibration.amplitude=1.2\n'; cat "$f"; } >"$corpus/config/$name-override.toml"
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1 "$build/fuzz_make_checkpoints" configs/small.toml "$tmp"
for f in "$tmp"/*.h5; do
  name=$(basename "$f" .h5)
  { printf '\000'; cat "$f"; } >"$corpus/checkpoint/$name-raw"
  { printf '\001'; cat "$f"; } >"$corpus/checkpoint/$name-sealed"
done
echo "corpus: $(ls "$corpus/config" | wc -l) configs, $(ls "$corpus/checkpoint" | wc -l) checkpoints"
