#!/usr/bin/env bash
# Writes the table of every config key into docs/configuration.md, between
# its keys:begin and keys:end lines, from `vibrotriax keys --markdown` (the
# key registry). The unit test ConfigDocs.KeyTableIsTheRegistrys fails until
# this has been run after a key changed.
#   scripts/update-key-table.sh [BINARY]     (default: build/vibrotriax)
set -euo pipefail
cd "$(dirname "$0")/.."
binary=${1:-build/vibrotriax}
doc=docs/configuration.md
table=$(mktemp)
"$binary" keys --markdown >"$table"
awk -v table="$table" '
  /^<!-- keys:begin/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /^<!-- keys:end -->/ { skip = 0 }
  !skip' "$doc" >"$doc.tmp"
mv "$doc.tmp" "$doc"
rm -f "$table"
echo "update-key-table: $doc"
