#!/usr/bin/env bash
# Compiles the whole project (library, CLI, tests) with clang in
# build-clang/, Release and -march=native as users build it, and runs
# nothing: CI's check that the project stays buildable with a second
# compiler (GCC-only flags guarded, no GCC-only extensions).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
need=()
for p in clang libomp-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
((${#need[@]})) && ./scripts/apt-install.sh build-clang "${need[@]}"
build=${BUILD_DIR:-build-clang}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$build" -j"$(nproc)"
echo "build-clang: the project compiles with $(clang++ --version | head -n 1)"
