# Sourced by the pipeline test scripts: reading one metric from a run's metrics.json
# (pretty-printed, one `"key": value` per line).

# metric_value FILE KEY: prints KEY's value; fails, naming both, when it is absent or
# not a number (non-finite values are written as null and must never read as 0).
metric_value() {
  local v
  v=$(sed -n "/^ *\"$2\":/{s/^ *\"$2\": *\([^,]*\),\{0,1\} *\$/\1/p;q;}" "$1")
  [[ $v =~ ^-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?$ ]] || { echo "$2 = '$v' in $1 is not a number" >&2; return 1; }
  echo "$v"
}
