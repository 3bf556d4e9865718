#!/usr/bin/env bash
# Library code never writes to the terminal: notices and progress go through the Reporter the
# command installs (core/progress.h). Fails naming each library line that prints.
#   tests/library_output_test.sh SOURCE_DIR
set -euo pipefail
cd "$1"
pattern='\bstd::(cerr|cout|clog)\b|\b(printf|fprintf|vfprintf|puts|fputs|putchar|perror)[[:space:]]*\(|\bfmt::print[[:space:]]*\(|\bspdlog::'
libraries=()
for module in core objects sim dataset render refine learn bench; do libraries+=("$module/src" "$module/include"); done
hits=$(grep -nE "$pattern" -r --include='*.cc' --include='*.h' "${libraries[@]}" |
  grep -vE '^[^:]+:[0-9]+:[[:space:]]*//' || true)
if [[ -n "$hits" ]]; then
  echo "library code writes to the terminal (use graspflow::notice or Progress, core/progress.h):"
  echo "$hits"
  exit 1
fi
echo "no library source writes to the terminal"
