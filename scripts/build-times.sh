#!/usr/bin/env bash
# Measures what a newcomer waits for: a fresh clone of this repository, an empty cargo target
# directory, then the README's two commands and CI's clippy step, each timed.
#
#   scripts/build-times.sh [TARGET_DIR]
#
# TARGET_DIR (default: a new temporary directory) must be empty or absent; it is kept afterwards so
# that it can serve as a warm cache. Crate downloads are not timed: they come from cargo's registry
# cache if it is warm (a cold `cargo fetch` of the whole graph took 20 s on the machine the README's
# figures come from). Prints one line per step and a Markdown table at the end.
set -euo pipefail

repo=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel)
work=$(mktemp -d "${TMPDIR:-/tmp}/psps-build-times.XXXXXX")
target=${1:-$work/target}
if [ -e "$target" ] && [ -n "$(ls -A "$target" 2>/dev/null)" ]; then
    echo "build-times: $target is not empty; give an empty or absent directory" >&2
    exit 2
fi
mkdir -p "$target"
export CARGO_TARGET_DIR=$target
export CARGO_TERM_COLOR=never

git clone --quiet "$repo" "$work/clone"
cd "$work/clone"
echo "build-times: clone of $(git rev-parse --short HEAD) in $work/clone, target $target, $(nproc) cores"

declare -a names secs cpus
step() {
    local name=$1
    shift
    local t0 t1
    t0=$(date +%s.%N)
    # CPU time (user + sys of the step and its children) next to the wall time: on a shared machine
    # the wall time moves with the load, the CPU time much less.
    TIMEFORMAT='%U %S'
    { time "$@" >"$work/$name.log" 2>&1; } 2>"$work/$name.cpu" || {
        echo "build-times: step '$name' failed; see $work/$name.log" >&2
        tail -20 "$work/$name.log" >&2
        exit 1
    }
    t1=$(date +%s.%N)
    names+=("$name")
    secs+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')")
    cpus+=("$(awk '{ printf "%.1f", $1 + $2 }' "$work/$name.cpu")")
    printf 'build-times: %-40s %7.1f s wall, %7.1f s CPU, load %s\n' "$name" "${secs[-1]}" "${cpus[-1]}" "$(cut -d' ' -f1-3 /proc/loadavg)"
}

step "cargo run --release -- run" cargo run --release -- run --out "$work/out"
step "cargo test --release" cargo test --release
step "cargo clippy --release --all-targets" cargo clippy --release --all-targets -- -D warnings

echo
echo "| step (fresh clone, empty target dir, $(nproc) cores) | wall time | CPU time |"
echo "|---|---|---|"
for i in "${!names[@]}"; do
    printf '| `%s` | %s min | %s min |\n' "${names[$i]}" \
        "$(awk -v s="${secs[$i]}" 'BEGIN { printf "%.1f", s / 60 }')" \
        "$(awk -v s="${cpus[$i]}" 'BEGIN { printf "%.1f", s / 60 }')"
done
echo
echo "build-times: the run's results are in $work/out"
