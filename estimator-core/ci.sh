#!/usr/bin/env bash
# CI for estimator-core: lint, host tests, no_std proof, Cortex-M4F firmware under QEMU with
# bit-identical golden vectors (and the Cortex-M7 build), the C interface (header, host gcc and
# arm-none-eabi-gcc programs, same bits), host instructions (callgrind), M4F budgets, cycle
# estimates, bounded fuzzing.
# Idempotent; installs what it needs.
# Prints PASS/FAIL per step and exits nonzero if any step fails.
#
# Environment: CARGO_TARGET_DIR (host workspace; default <repo>/target); the separate
# workspaces build in $CARGO_TARGET_DIR-{nostd,firmware,firmware-m7,capi,fuzz}. FUZZ_SECONDS
# (default 30).
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
export CI=${CI:-1}
T=${CARGO_TARGET_DIR:-$ROOT/target}
export CARGO_TARGET_DIR=$T
FUZZ_SECONDS=${FUZZ_SECONDS:-30}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
FAILED=()

step() { # name command...
    local name=$1
    shift
    echo "=== $name"
    if "$@"; then
        echo "PASS: $name"
    else
        echo "FAIL: $name"
        FAILED+=("$name")
    fi
}

apt_install() { # package...
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null
    else
        sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null
    fi
}

install_tools() {
    command -v qemu-system-arm >/dev/null || apt_install qemu-system-arm
    command -v arm-none-eabi-gcc >/dev/null || apt_install gcc-arm-none-eabi
    command -v cbindgen >/dev/null || cargo install cbindgen --version 0.29.4 --locked --quiet
    rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || rustup target list --installed | grep -q thumbv7em-none-eabihf
    rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal >/dev/null
    command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked --quiet
    command -v qemu-system-arm >/dev/null && command -v cc >/dev/null && command -v cargo-fuzz >/dev/null &&
        command -v arm-none-eabi-gcc >/dev/null && command -v cbindgen >/dev/null
}

fmt_check() {
    cargo fmt -p estimator-core --check &&
        (cd estimator-core/check-nostd && cargo fmt --check) &&
        (cd estimator-core/capi && cargo fmt --all --check) &&
        (cd firmware && cargo fmt --check) &&
        (cd fuzz && cargo fmt --check)
}

clippy() {
    cargo clippy --release -p estimator-core --all-targets --quiet -- -D warnings &&
        (cd estimator-core/capi && CARGO_TARGET_DIR=$T-capi cargo clippy --release --quiet --workspace --all-targets -- -D warnings) &&
        (cd firmware && CARGO_TARGET_DIR=$T-firmware cargo clippy --release --quiet -- -D warnings) &&
        (cd firmware && CARGO_TARGET_DIR=$T-firmware cargo clippy --release --quiet --features replay -- -D warnings)
}

nostd_proof() {
    # A #![no_std] staticlib with its own panic handler: std anywhere in the graph is a
    # duplicate lang item. Built for the host and for the Cortex-M4F.
    (cd estimator-core/check-nostd &&
        CARGO_TARGET_DIR=$T-nostd cargo build --release --quiet &&
        CARGO_TARGET_DIR=$T-nostd cargo build --release --quiet --target thumbv7em-none-eabihf)
}

FW=$T-firmware/thumbv7em-none-eabihf/release/windswarm-firmware
# Kept after the run, so a later `cargo test` under CI can point WINDSWARM_FIRMWARE_OUT here.
GOLDEN_OUT=$T-firmware/firmware-golden.txt
firmware_golden() {
    (cd firmware && CARGO_TARGET_DIR=$T-firmware cargo build --release --quiet) || return 1
    rm -f "$GOLDEN_OUT"
    timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -display none -serial null \
        -monitor none -semihosting-config enable=on,target=native,arg=fw,arg=golden \
        -kernel "$FW" >"$OUT/firmware-golden.txt" || { tail -5 "$OUT/firmware-golden.txt"; return 1; }
    mv "$OUT/firmware-golden.txt" "$GOLDEN_OUT"
    grep -E '^(STACK|DONE)' "$GOLDEN_OUT"
    echo "firmware output: $GOLDEN_OUT"
}

# The replay firmware for `sim-host replay --via qemu` (its workspace test compares it with the
# other routes: .ci/run points WINDSWARM_QEMU_FIRMWARE here). A smoke run: a byte stream with
# one damaged frame is reported on semihosting stderr, and the firmware keeps running.
REPLAY_FW=$T-firmware/thumbv7em-none-eabihf/release/windswarm-replay
firmware_replay() {
    (cd firmware && CARGO_TARGET_DIR=$T-firmware cargo build --release --quiet --features replay --bin windswarm-replay) || return 1
    (printf 'not a frame\0'; sleep 2) | timeout 5 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -display none \
        -monitor none -serial stdio -semihosting-config enable=on,target=native -kernel "$REPLAY_FW" \
        >/dev/null 2>"$OUT/replay-smoke.txt"
    grep -q 'windswarm-replay: dropped a frame' "$OUT/replay-smoke.txt" || { cat "$OUT/replay-smoke.txt"; return 1; }
    echo "replay firmware: $REPLAY_FW"
}

# The Rust firmware built for the Cortex-M7 (-C target-cpu=cortex-m7, as count-instructions.sh
# CORE=m7 builds it) on mps2-an500: the same bits as the M4F.
FW_M7=$T-firmware-m7/thumbv7em-none-eabihf/release/windswarm-firmware
firmware_m7_golden() {
    (cd firmware && CARGO_TARGET_DIR=$T-firmware-m7 RUSTFLAGS="-C link-arg=-Tlink.x -C target-cpu=cortex-m7" \
        cargo build --release --quiet) || return 1
    timeout 300 qemu-system-arm -machine mps2-an500 -cpu cortex-m7 -display none -serial null \
        -monitor none -semihosting-config enable=on,target=native,arg=fw,arg=golden \
        -kernel "$FW_M7" >"$OUT/firmware-m7.txt" || { tail -5 "$OUT/firmware-m7.txt"; return 1; }
    grep -q '^DONE' "$OUT/firmware-m7.txt" && same_bits "$OUT/firmware-m7.txt" "Rust firmware, M7"
}

# The G lines of an output file equal the M4F Rust firmware's and the host's committed bits.
same_bits() { # output-file label
    local n
    n=$(grep -c '^G ' "$1")
    [ "$n" = "$(wc -l <estimator-core/tests/data/golden_expected.txt)" ] || { echo "$2: $n lines"; return 1; }
    grep '^G ' "$1" | diff -q - estimator-core/tests/data/golden_expected.txt >/dev/null &&
        grep '^G ' "$1" | diff -q - <(grep '^G ' "$GOLDEN_OUT") >/dev/null &&
        echo "$2: $n estimates bit-identical to the host's and the M4F Rust firmware's" ||
        { echo "$2 differs:"; grep '^G ' "$1" | diff - estimator-core/tests/data/golden_expected.txt | head; return 1; }
}

# The C interface: header regenerated and compared, its Rust tests, then the C program (only
# the header) built with gcc for the host and with arm-none-eabi-gcc for the M4F, run on the
# host, on mps2-an386 (M4F) and mps2-an500 (M7), each giving the Rust firmware's bits.
c_interface() {
    (cd estimator-core/capi && CARGO_TARGET_DIR=$T-capi cargo test --release --quiet -p estimator-capi) &&
        estimator-core/capi/build-c.sh "$OUT/c" || return 1
    "$OUT/c/golden-host" >"$OUT/c-host.txt" && same_bits "$OUT/c-host.txt" "C, host gcc" || return 1
    local m
    for m in "mps2-an386 cortex-m4 M4F" "mps2-an500 cortex-m7 M7"; do
        set -- $m
        timeout 300 qemu-system-arm -machine "$1" -cpu "$2" -display none -serial null -monitor none \
            -semihosting-config enable=on,target=native -kernel "$OUT/c/golden-m4f.elf" \
            >"$OUT/c-$3.txt" || { tail -5 "$OUT/c-$3.txt"; return 1; }
        same_bits "$OUT/c-$3.txt" "C, arm-none-eabi-gcc on the $3" || return 1
    done
}

host_tests() {
    # Includes tests/firmware_bits.rs, which compares the QEMU output with the host bit for bit.
    WINDSWARM_FIRMWARE_OUT=$GOLDEN_OUT cargo test --release -p estimator-core --quiet
}

# Host (x86_64) instructions per inference by callgrind, (Ir(11) - Ir(1)) / 10 of
# examples/infer_callgrind.rs, for the CI golden model and the shipped weights/default.bin:
# at most 2 per multiply-add (issue 10's target), and at least 0.5 (4-lane SSE without FMA
# needs 0.75: less means the counting broke).
host_instructions() {
    command -v valgrind >/dev/null || apt_install valgrind || return 1
    cargo build --release --quiet -p estimator-core --example infer_callgrind || return 1
    local ex=$T/release/examples/infer_callgrind blob a b macs
    for blob in estimator-core/tests/data/golden_default.bin weights/default.bin; do
        a=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$ex" 1 "$blob" 2>&1 | sed -n 's/.*Collected : //p')
        b=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$ex" 11 "$blob" 2>&1 | sed -n 's/.*Collected : //p')
        macs=$("$ex" 1 "$blob" 2>&1 >/dev/null | sed -n 's/.*: \([0-9]*\) multiply-adds.*/\1/p')
        awk -v f="$blob" -v a="${a:-0}" -v b="${b:-0}" -v m="${macs:-0}" 'BEGIN {
            per = (b - a) / 10
            printf "%s: %.1f host instructions per inference, %.2f x its %d multiply-adds\n", f, per, (m > 0 ? per / m : 0), m
            exit !(m > 0 && per >= 0.5 * m && per <= 2 * m) }' || return 1
    done
}

# At least one M4F instruction per multiply-add of the default model
# (Arch::DEFAULT.macs_per_inference() = 261 216): a count below it means the counting broke.
MIN_PLAUSIBLE_INSNS=261216
# The budgets: the golden model's count with the blocked layout and the table activations
# (674 508 instructions, 1 379 160 estimated cycles) and an 11 % margin on the instructions;
# the cycles at the M4F target of 1.5 M (9 % of a 168 MHz core at 10 Hz). The instruction
# budget was 1 000 000 for the first Cortex-M kernels (899 477), 2 000 000 for the portable
# code (1 517 695).
MAX_INSNS=750000
MAX_CYCLES=1500000

# The budget gate on a count-instructions.sh output: fails on a missing, zero or implausibly
# small instruction count (a plugin that prints nothing), and on any budget exceeded.
budget_gate() { # counts-file
    awk -v min="$MIN_PLAUSIBLE_INSNS" -v max="$MAX_INSNS" -v maxc="$MAX_CYCLES" '
        $1 == "infer-fast" { insns = $2 }
        $1 == "cycles-infer-fast" { cycles = $3 }
        $1 == ".data" { ram += $2 } $1 == ".bss" { ram += $2 } $1 == ".uninit" { ram += $2 }
        $1 == "STACK" { ram += $2 }
        END {
            ok = 1
            if (insns == "" || insns + 0 < min) { print "no plausible instruction count (\"" insns "\" < " min "): the counting plugin printed nothing?"; ok = 0 }
            else if (insns + 0 > max) { print "default model: " insns " M4F instructions per inference > " max; ok = 0 }
            if (cycles == "" || cycles + 0 < min) { print "no plausible cycle estimate (\"" cycles "\")"; ok = 0 }
            else if (cycles + 0 > maxc) { print "default model: " cycles " estimated M4F cycles per inference > " maxc; ok = 0 }
            if (ram == 0 || ram > 32768) { print "RAM " ram " bytes > 32 KiB (or not measured)"; ok = 0 }
            printf "default model: %.0f instructions and %.0f estimated cycles per inference, RAM %d bytes (.data+.bss+stack)\n", insns, cycles, ram
            exit !ok
        }' "$1"
}

gate_refuses_empty_counts() {
    # What count-instructions.sh printed when the plugin printed nothing: (0 - 0) / N = 0.
    printf 'infer-fast            0.0\n.data 9568\n.bss 12\nSTACK 2120 bytes used of 20000\n' >"$OUT/fake0.txt"
    # And a run where the line is missing altogether.
    printf '.data 9568\n.bss 12\nSTACK 2120 bytes used of 20000\n' >"$OUT/fake1.txt"
    # The first Cortex-M kernels' counts, over both budgets now; then instructions within
    # and cycles over.
    printf 'infer-fast       899477.2\ncycles-infer-fast m4 1874001\n.data 9568\n.bss 12\nSTACK 2120 bytes used of 20000\n' >"$OUT/over.txt"
    printf 'infer-fast       690000.0\ncycles-infer-fast m4 1600000\n.data 9568\n.bss 12\nSTACK 2120 bytes used of 20000\n' >"$OUT/over-cycles.txt"
    printf 'infer-fast       674508.3\ncycles-infer-fast m4 1379160\n.data 9568\n.bss 12\nSTACK 2120 bytes used of 20000\n' >"$OUT/real.txt"
    ! budget_gate "$OUT/fake0.txt" && ! budget_gate "$OUT/fake1.txt" && ! budget_gate "$OUT/over.txt" &&
        ! budget_gate "$OUT/over-cycles.txt" && budget_gate "$OUT/real.txt"
}

m4f_budgets() {
    CARGO_TARGET_DIR=$T-firmware CORE=m4 firmware/count-instructions.sh 5 | tee "$OUT/counts.txt" || return 1
    budget_gate "$OUT/counts.txt" &&
        blob=$(stat -c %s estimator-core/tests/data/golden_default.bin) &&
        echo "default weight blob: $blob bytes" && [ "$blob" -le 262144 ]
}

# Cortex-M7 instructions and estimated cycles (no budget: the M4F is the binding core).
m7_counts() {
    CARGO_TARGET_DIR=$T-firmware CORE=m7 firmware/count-instructions.sh 5 | tee "$OUT/counts-m7.txt" || return 1
    awk -v min="$MIN_PLAUSIBLE_INSNS" '$1 == "infer-fast" { i = $2 } END { exit !(i + 0 >= min) }' "$OUT/counts-m7.txt"
}

fuzz() {
    local t rc
    for t in blob_load push_frames capi_entry link_decode; do
        rm -rf "$OUT/corpus-$t" && mkdir -p "$OUT/corpus-$t" || return 1
        # push_frames and link_decode run only safe code: without AddressSanitizer they do
        # 20x the inputs. capi_entry keeps it (raw pointers), as does blob_load.
        local san=address
        [ "$t" = push_frames ] || [ "$t" = link_decode ] && san=none
        # New inputs go to the temporary first corpus; the committed seeds stay untouched.
        (cd fuzz && CARGO_TARGET_DIR=$T-fuzz cargo +nightly fuzz run -O -s "$san" "$t" "$OUT/corpus-$t" \
            "corpus/$t" -- -max_total_time="$FUZZ_SECONDS" -max_len=8192) >"$OUT/fuzz-$t.log" 2>&1
        rc=$?
        grep -E '^Done' "$OUT/fuzz-$t.log" | sed "s/^/$t: /"
        if [ "$rc" != 0 ]; then
            tail -40 "$OUT/fuzz-$t.log"
            return 1
        fi
    done
}

step "install tools (qemu-system-arm, thumbv7em target, nightly, cargo-fuzz)" install_tools
step "rustfmt" fmt_check
step "clippy (core denies unwrap/expect/panic/indexing outside tests)" clippy
step "no_std proof (check-nostd staticlib, host + thumbv7em)" nostd_proof
step "firmware golden run under qemu-system-arm -machine mps2-an386" firmware_golden
step "replay firmware (sim-host replay --via qemu) builds and answers on its UART" firmware_replay
step "Rust firmware for the M7 (mps2-an500): same bits" firmware_m7_golden
step "C interface: header current, tests, gcc + arm-none-eabi-gcc programs give the same bits" c_interface
step "host tests + firmware bits == host bits" host_tests
step "host instructions per inference <= 2x the multiply-adds (callgrind)" host_instructions
step "budget gate refuses a zero, missing or over-budget instruction count" gate_refuses_empty_counts
step "M4F budgets (instructions, RAM, weights)" m4f_budgets
step "M7 instructions and estimated cycles" m7_counts
step "fuzz blob_load, push_frames, capi_entry and link_decode (${FUZZ_SECONDS} s each)" fuzz

if [ ${#FAILED[@]} -gt 0 ]; then
    printf 'FAIL: %s\n' "${FAILED[@]}"
    echo "estimator-core CI: FAILED (${#FAILED[@]} step(s))"
    exit 1
fi
echo "estimator-core CI: PASS"
