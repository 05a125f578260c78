#!/usr/bin/env bash
# Checks the README's install command: `cargo install --locked --path .` into a
# temporary root, then runs the installed `psps --help`. With the release build
# already in CARGO_TARGET_DIR (or target/), as after `cargo test --release`, it
# relinks nothing it does not have to: cargo install --path uses that target
# dir and the release profile. Prints what it cost.
set -euo pipefail
cd "$(dirname "$0")/.."

root=$(mktemp -d "${TMPDIR:-/tmp}/psps-install.XXXXXX")
trap 'rm -rf "$root"' EXIT

now() { echo "${EPOCHREALTIME:-$(date +%s)}"; } # bash 5, else whole seconds (macOS bash 3.2)
t0=$(now)
if ! cargo install --locked --path . --root "$root"; then
    echo "test-install: FAILED: cargo install --locked --path . --root $root" >&2
    exit 1
fi
if ! "$root/bin/psps" --help >"$root/help.txt"; then
    echo "test-install: FAILED: the installed psps --help exited non-zero" >&2
    exit 1
fi
if ! grep -q "sweep" "$root/help.txt"; then
    echo "test-install: FAILED: the installed psps --help does not list the commands:" >&2
    cat "$root/help.txt" >&2
    exit 1
fi
echo "test-install: cargo install --locked --path . + psps --help passed in" \
    "$(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }') s"
