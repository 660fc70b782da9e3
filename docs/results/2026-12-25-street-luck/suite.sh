# The luck suite's one command, sourced by run.sh and stream.sh so that
# both run the same grid (stream.sh's task indices are this grid's).
luck_out=runs/street-luck
luck_suite() {
  "${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet \
    --config config/experiments/siphon-chosen.toml --methods siphon,siphon-corrections --variations 3 \
    --out "$luck_out" "$@"
}
