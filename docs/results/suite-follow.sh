# Sourced by the results folders' resume scripts: seeds a suite's run
# folder with the summaries committed beside them, and copies what the
# suite writes back into the results folder while it runs.

# seed_runs OUT SUMMARY.json... : each committed summary becomes its
# experiment's finished run in OUT (one already there is kept).
seed_runs() {
  local out=$1 f n
  shift
  for f in "$@"; do
    [ -e "$f" ] || continue
    n=$(basename "$f" .json)
    mkdir -p "$out/$n"
    [ -f "$out/$n/summary.json" ] || cp "$f" "$out/$n/summary.json"
  done
}

# follow_suite PID OUT HERE : every 30 s while PID runs (and once after it
# ends), copies each summary in OUT that changed into HERE/summaries/ and
# the suite's tables into HERE; commit them as they come.
follow_suite() {
  local pid=$1 out=$2 here=$3 f n
  while kill -0 "$pid" 2>/dev/null; do
    sleep 30
    for f in "$out"/*/summary.json; do
      [ -e "$f" ] || continue
      n=$(basename "$(dirname "$f")")
      cmp -s "$f" "$here/summaries/$n.json" || cp "$f" "$here/summaries/$n.json"
    done
    for f in suite.md suite.json suite-completed.png; do
      [ -f "$out/$f" ] && cp "$out/$f" "$here/$f"
    done
  done
}

# validation_candidate OUT KEEP CONFIG METHOD SETS : one candidate of a
# validation round, `supervisor suite --split validation` of METHOD on
# SETS with CONFIG, in run folder OUT (log OUT.log), seeded from and
# copied back to KEEP/summaries; returns when it ends.
validation_candidate() {
  local out=$1 keep=$2 config=$3 method=$4 sets=$5
  mkdir -p "$keep/summaries" "$out"
  seed_runs "$out" "$keep"/summaries/*.json
  "${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet --split validation \
    --config "$config" --methods "$method" --sets "$sets" --out "$out" > "$out.log" 2>&1 &
  follow_suite $! "$out" "$keep"
}
