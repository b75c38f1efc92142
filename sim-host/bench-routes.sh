#!/usr/bin/env bash
# Frames per second of `sim-host replay` per route, on a flight log you give (two runs each),
# and a check that every route wrote the same bytes.
# Usage: sim-host/bench-routes.sh LOG [--weights BLOB]; binaries from $CARGO_TARGET_DIR/release.
# The qemu route runs when qemu-system-arm is on PATH and the replay firmware is at
# $QEMU_FIRMWARE (default firmware/target/thumbv7em-none-eabihf/release/windswarm-replay, built
# by `cd firmware && cargo build --release --features replay --bin windswarm-replay`).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
B=${CARGO_TARGET_DIR:-$ROOT/target}/release
LOG=$1
shift
QEMU_FIRMWARE=${QEMU_FIRMWARE:-$ROOT/firmware/target/thumbv7em-none-eabihf/release/windswarm-replay}
ROUTES=(in-process pipe udp serial)
if command -v qemu-system-arm >/dev/null && [ -f "$QEMU_FIRMWARE" ]; then
    ROUTES+=(qemu)
else
    echo "qemu route skipped: qemu-system-arm or $QEMU_FIRMWARE missing" >&2
fi
# With no arguments the drag inversion answers alone (the stand-in then gets no blob).
replay_args=("$@")
[ $# -eq 0 ] && replay_args=(--weights physics)
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
for via in "${ROUTES[@]}"; do
    extra=()
    pid=
    if [ "$via" = serial ]; then
        "$B/windswarm-standin" --pty "$@" >"$OUT/pty.txt" &
        pid=$!
        for _ in $(seq 50); do [ -s "$OUT/pty.txt" ] && break; sleep 0.1; done
        extra=(--device "$(awk '{print $2}' "$OUT/pty.txt")")
    fi
    [ "$via" = qemu ] && extra=(--firmware "$QEMU_FIRMWARE")
    for _ in 1 2; do
        "$B/sim-host" replay --log "$LOG" --out "$OUT/$via.csv" --via "$via" "${extra[@]}" "${replay_args[@]}" 2>&1 |
            grep 'frames/s'
    done
    [ -n "$pid" ] && kill "$pid"
done
cd "$OUT" && md5sum ./*.csv
