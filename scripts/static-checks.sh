#!/usr/bin/env bash
# Static checks of the project's own code (src/, fuzz/; not tests/, not
# third-party headers): the layers of src/ (scripts/layer-check.py), cppcheck
# and clang-tidy (.clang-tidy). Exits non-zero on any finding that is not
# suppressed with a reason below.
#
#   scripts/static-checks.sh             # all three
#   scripts/static-checks.sh layers      # one of them (CI runs this one)
#   scripts/static-checks.sh cppcheck
#   scripts/static-checks.sh clang-tidy
#   scripts/static-checks.sh conversion  # counts -Wconversion -Wsign-conversion
#                                        # warnings (a report, never fails)
#
# The compile commands come from a configure-only CMake run in build-hard/
# (-DCMAKE_EXPORT_COMPILE_COMMANDS=ON); nothing is compiled.
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
build=${BUILD_DIR:-build-hard}
jobs=${JOBS:-2}

status=0
if [[ $what == all || $what == layers ]]; then
  # An include that points up a layer, or into another module's detail/.
  echo "static-checks: layers"
  scripts/layer-check.py || status=1
  [[ $what == layers ]] && exit "$status"
fi

./scripts/install-deps.sh
need=()
for p in cppcheck clang-tidy; do
  command -v "$p" >/dev/null || need+=("$p")
done
if ((${#need[@]})); then
  echo "static-checks: installing ${need[*]}"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
# The one generated header (the source revision), which both tools include.
cmake --build "$build" --target vt_source_revision >/dev/null

sources=(src/*/*.cpp)

if [[ $what == all || $what == cppcheck ]]; then
  echo "static-checks: cppcheck"
  # Suppressions, each with its reason:
  #  *:/usr/*                 third-party headers (Eigen, HDF5, fmt, toml++, CLI11)
  #  missingIncludeSystem     cppcheck does not need the system headers' bodies
  #  unmatchedSuppression     the list is shared by all files
  #  useStlAlgorithm          a style opinion (raw loops are the kernels' point)
  #  knownConditionTrueFalse:src/cli/main.cpp   the last `return 2` is reached
  #                           only when CLI11's require_subcommand changes
  # Inline `// cppcheck-suppress` comments are honoured (--inline-suppr).
  cppcheck --quiet --error-exitcode=1 --inline-suppr --std=c++20 --language=c++ \
    --enable=warning,performance,portability -j "$jobs" \
    -I src -I "$build/generated" -D__GNUC__ -DVIBROTRIAX_VERSION='"0"' -DVIBROTRIAX_BUILD_TYPE='"x"' \
    --suppress='*:/usr/*' --suppress=missingIncludeSystem --suppress=unmatchedSuppression \
    --suppress=useStlAlgorithm \
    --suppress=knownConditionTrueFalse:src/cli/main.cpp \
    "${sources[@]}" fuzz/*.cpp || status=1
fi

if [[ $what == all || $what == clang-tidy ]]; then
  echo "static-checks: clang-tidy"
  # The compile commands are GCC's: drop the flag clang does not know
  # (-mtune-ctrl=...) into a copy, and silence clang's notes on the rest.
  tidy_db=$build/clang-tidy
  mkdir -p "$tidy_db"
  python3 - "$build/compile_commands.json" "$tidy_db/compile_commands.json" <<'PY'
import json, re, sys
commands = json.load(open(sys.argv[1]))
for c in commands:
    c["command"] = re.sub(r'"?-mtune-ctrl=[^ ]*', "", c["command"])
json.dump(commands, open(sys.argv[2], "w"), indent=1)
PY
  extra=(-extra-arg=-Wno-unknown-warning-option -extra-arg=-Wno-unused-command-line-argument)
  log=$build/clang-tidy.log
  if ! run-clang-tidy -quiet -j "$jobs" -p "$tidy_db" "${extra[@]}" \
       '^'"$(pwd)"'/src/' >"$log" 2>&1; then
    status=1
  fi
  # run-clang-tidy exits 0 on warnings: count them ourselves.
  sed -i 's/\x1b\[[0-9;]*m//g' "$log"  # clang-tidy's colours
  # (grep finds nothing on a clean run: under pipefail that must not end the script.)
  findings=$({ grep -E '^/.*: (warning|error):' "$log" || true; } | sort -u | wc -l)
  grep -E '^/.*: (warning|error):' "$log" | sort -u || true
  echo "static-checks: clang-tidy: $findings finding(s) (full output: $log)"
  ((findings == 0)) || status=1
fi

if [[ $what == conversion ]]; then
  # Syntax-only passes of every project source with the build's own flags
  # plus -Wconversion -Wsign-conversion; counts distinct warnings per file.
  log=$build/conversion.log
  python3 - "$build/compile_commands.json" "$log" <<'PY'
import json, re, shlex, subprocess, sys
commands, log = json.load(open(sys.argv[1])), sys.argv[2]
seen, per_file = set(), {}
with open(log, "w") as out:
    for c in commands:
        if "/src/" not in c["file"]:
            continue
        args = shlex.split(c["command"])
        keep = []
        skip = False
        for a in args:
            if skip:
                skip = False
                continue
            if a == "-o":
                skip = True
                continue
            if a == "-c":
                continue
            keep.append(a)
        keep += ["-c", c["file"], "-fsyntax-only", "-Wconversion", "-Wsign-conversion"]
        r = subprocess.run(keep, cwd=c["directory"], capture_output=True, text=True)
        out.write(r.stderr)
        for line in r.stderr.splitlines():
            m = re.match(r"(/\S+?):(\d+):(\d+): warning: .*\[(-W[a-z-]+)\]", line)
            if m and "/usr/" not in m.group(1) and m.groups() not in seen:
                seen.add(m.groups())
                key = (m.group(1).split("/main/")[-1], m.group(4))
                per_file[key] = per_file.get(key, 0) + 1
total = sum(per_file.values())
for (f, w), n in sorted(per_file.items(), key=lambda kv: -kv[1]):
    print(f"  {n:4d}  {w:20s} {f}")
print(f"static-checks: {total} distinct -Wconversion/-Wsign-conversion warnings in the project's code (log: {log})")
PY
  exit 0
fi

((status == 0)) && echo "static-checks: clean"
exit "$status"
