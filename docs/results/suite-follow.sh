# Sourced by the results folders' resume scripts: seeds a suite's run
# folder with the summaries committed beside them, and copies what the
# suite writes back into the results folder while it runs.

# qhebb_supervisor ARGS... : the release supervisor the scripts run
# ($QHEBB_BIN, else $CARGO_TARGET_DIR/release, else target/release).
qhebb_supervisor() {
  "${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor "$@"
}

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
  qhebb_supervisor suite --quiet --split validation \
    --config "$config" --methods "$method" --sets "$sets" --out "$out" > "$out.log" 2>&1 &
  follow_suite $! "$out" "$keep"
}

# test_run OUT HERE CONFIG METHOD SETS : the test run of a round's winner,
# `supervisor suite` (the test split) of METHOD on SETS with CONFIG over 3
# variations in run folder OUT, seeded from HERE/summaries: two streams on
# two cores (tasks 0 then 2, and task 1; logs OUT.task-N.log), then the
# suite's tables and every summary copied into HERE; returns when done.
test_run() {
  local out=$1 here=$2 config=$3 method=$4 sets=$5 a b f
  mkdir -p "$here/summaries" "$out"
  seed_runs "$out" "$here"/summaries/*.json
  suite() { qhebb_supervisor suite --quiet --config "$config" --methods "$method" --sets "$sets" --variations 3 --out "$out" "$@"; }
  (suite --task 0 > "$out.task-0.log" 2>&1; suite --task 2 > "$out.task-2.log" 2>&1) &
  a=$!
  suite --task 1 > "$out.task-1.log" 2>&1 &
  b=$!
  follow_suite $a "$out" "$here" &
  wait $b
  wait $a
  suite --status > "$out.status.log" 2>&1
  wait
  for f in suite.md suite.json suite-completed.png; do [ -f "$out/$f" ] && cp "$out/$f" "$here/$f"; done
  for f in "$out"/*/summary.json; do cp "$f" "$here/summaries/$(basename "$(dirname "$f")").json"; done
}
