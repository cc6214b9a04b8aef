#!/usr/bin/env bash
# Bounded fuzzing (cargo-fuzz / libFuzzer, nightly toolchain) of the two parsers that take files
# from users: the scene parser (+ validation + pre-flight) and the signal reader (+ classifier).
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET]      60 by default
#
# Seeds: fuzz/seeds/{scene,signal}; the growing corpus goes to fuzz/corpus (not committed). A
# crash leaves fuzz/artifacts/TARGET/crash-* and this script exits non-zero: turn the input into
# a regression test (crates/classify/tests/input.rs or crates/cli/tests/cli.rs).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
secs=${1:-60}
command -v cargo-fuzz >/dev/null 2>&1 || cargo install cargo-fuzz --locked
rustup toolchain list | grep -q nightly || rustup toolchain install nightly --profile minimal
cd "$top/fuzz"
for pair in "scene_parser scene" "signal_reader signal"; do
  set -- $pair
  mkdir -p "corpus/$1"
  echo "fuzzing $1 for $secs s"
  cargo +nightly fuzz run "$1" "corpus/$1" "seeds/$2" -- -max_total_time="$secs" -max_len=65536 -timeout=10
done
echo "no crash in $secs s per target"
