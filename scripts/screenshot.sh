#!/usr/bin/env bash
# Screenshots of the demo rollout in the rerun web viewer, in headless Chromium.
#
#   scripts/screenshot.sh [RUN.rrd] [OUTDIR]
#
# Opens RUN.rrd (default out/rice-serving/run.rrd, made with
# `cargo run --release -- run` when missing) with `rerun --serve-web`, loads
# the viewer in headless Chromium (playwright-core), and writes three PNGs of
# the demonstration's rollout with the recording's default blueprint:
#   OUTDIR/demo-scoop.png  the spoon in the rice container
#   OUTDIR/demo-carry.png  the loaded spoon on its way to the target bowl
#   OUTDIR/demo-pour.png   the grains falling into the target bowl
# (OUTDIR default out/screenshots). Each is checked not to be blank: the 3D
# view's pixels vary, show the container's blue, and change between moments.
# Exit 0 when all three pass, 1 when one does not, 2 on bad input.
#
# The moments are times on the `search_time` timeline, where the demo comes
# first (so they are its sim times, s): SCOOP_T, CARRY_T, POUR_T override them.
#
# Installs what is missing (as root: apt-get; the rest under the cache folder
# ${PSPS_CACHE:-~/.cache/psps-bench}): the Debian package chromium, node and
# npm, the npm package playwright-core, and a venv with rerun-sdk 0.36.
# Stops only the viewer server it started (by its pid).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/.." && pwd)
rrd=${1:-$root/out/rice-serving/run.rrd}
outdir=${2:-$root/out/screenshots}
cache=${PSPS_CACHE:-$HOME/.cache/psps-bench}
# the bundled demo: the spoon fills at 3.7-5.1 s, carries 6-9.5 s, empties at 9.6-10.2 s
scoop_t=${SCOOP_T:-4.6}
carry_t=${CARRY_T:-7.5}
pour_t=${POUR_T:-9.9}

say() { echo "screenshot.sh: $*" >&2; }

apt_install() {
    if [ "$(id -u)" != 0 ]; then
        say "missing $*: install it (apt-get install $*) or run this as root"
        exit 2
    fi
    say "installing $* (apt-get)"
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null
}

# --- tools
chromium=${CHROMIUM:-/usr/bin/chromium}
[ -x "$chromium" ] || apt_install chromium
command -v node >/dev/null && command -v npm >/dev/null || apt_install nodejs npm
node_dir=$cache/screenshot-node
if [ ! -d "$node_dir/node_modules/playwright-core" ]; then
    say "installing playwright-core (npm) into $node_dir"
    mkdir -p "$node_dir"
    (cd "$node_dir" && { [ -f package.json ] || npm init -y >/dev/null; } &&
        npm install --silent --no-audit --no-fund playwright-core >/dev/null)
fi
rerun=$(command -v rerun || true)
if [ -z "$rerun" ] || ! "$rerun" --version 2>/dev/null | grep -q '^rerun-cli 0\.36\.'; then
    venv=$cache/venv-screenshot
    if [ ! -x "$venv/bin/rerun" ]; then
        say "installing rerun-sdk 0.36 (pip) into $venv"
        python3 -m venv "$venv"
        "$venv/bin/pip" install -q 'rerun-sdk==0.36.*'
    fi
    rerun=$venv/bin/rerun
fi
export CI=1 # no analytics banner or upload from the rerun CLI

# --- the recording
if [ ! -f "$rrd" ]; then
    if [ $# -ge 1 ]; then
        say "no such recording: $rrd"
        exit 2
    fi
    say "no $rrd yet: running the main job (cargo run --release -- run)"
    (cd "$root" && cargo run --release -- run)
fi
mkdir -p "$outdir"

# --- the viewer server, on free ports
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
web_port=$(free_port)
grpc_port=$(free_port)
log=$(mktemp)
profile=$(mktemp -d)
"$rerun" --serve-web --bind 127.0.0.1 --web-viewer-port "$web_port" --port "$grpc_port" "$rrd" >"$log" 2>&1 &
server=$!
cleanup() {
    kill "$server" 2>/dev/null || true
    wait "$server" 2>/dev/null || true
    rm -rf "$profile" "$log"
}
trap cleanup EXIT
for _ in $(seq 1 100); do
    if curl -fs "http://127.0.0.1:$web_port/" >/dev/null 2>&1; then break; fi
    if ! kill -0 "$server" 2>/dev/null; then
        say "rerun --serve-web stopped:"
        cat "$log" >&2
        exit 1
    fi
    sleep 0.2
done
url="http://127.0.0.1:$web_port/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A$grpc_port%2Fproxy"

# --- the screenshots
NODE_PATH=$node_dir/node_modules CHROMIUM=$chromium node "$here/screenshot.js" "$url" search_time "$profile" \
    "scoop=$scoop_t:$outdir/demo-scoop.png" \
    "carry=$carry_t:$outdir/demo-carry.png" \
    "pour=$pour_t:$outdir/demo-pour.png"
