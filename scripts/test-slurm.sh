#!/usr/bin/env bash
# Runs scripts/slurm-sweep.sh for real, on a single-node Slurm started here.
#
#   scripts/test-slurm.sh            # both checks below
#   scripts/test-slurm.sh --plain    # the plain array sweep only
#
# 1. Installs Slurm and munge from the Debian packages when missing (root,
#    apt-get), writes a private slurm.conf for this host, a munge key and
#    socket, in a temporary folder, and starts munged, slurmctld and slurmd
#    there (nothing under /etc is written; no cgroups: proctrack/linuxproc).
# 2. Runs the grid below locally (`psps sweep`, no Slurm) and merges it: the
#    reference summary.csv.
# 3. plain: a 4-task array of slurm-sweep.sh; waits (bounded) for every task
#    to end COMPLETED with exit 0, merges the shards, and checks that
#    summary.csv equals the reference byte for byte, and that the shards' rows,
#    together, are the reference's rows (no run missing, none twice).
# 4. cancel: the same array again; cancels task 2 half-way (scancel, once it
#    has written some rows and before it has all) and requeues it (`scontrol
#    requeue`), cancels task 3 half-way and submits it again on its own
#    (`sbatch --array=3 ... 4`); checks that both resumed (the log counts the
#    rows already done) and the same as in 3.
# It stops the daemons it started, by pid, on any exit. Exit 0: all passed;
# else a message saying what failed, with the logs' tails.
#
# Environment: PSPS_BIN (else the release binary, built if missing),
# PSPS_SLURM_SEEDS (grid size, default 0..500: 2000 runs, sized so that a
# shard runs for several seconds), PSPS_SLURM_TIMEOUT (s per wait, default 300),
# PSPS_SLURM_KEEP=1 (keep the temporary folder).
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

mode=all
case "${1:-}" in
    "") ;;
    --plain) mode=plain ;;
    -h | --help)
        sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'
        exit 0
        ;;
    *)
        echo "test-slurm.sh: unknown argument \`$1\` (expected --plain or nothing)" >&2
        exit 2
        ;;
esac

seeds=${PSPS_SLURM_SEEDS:-0..500}
timeout=${PSPS_SLURM_TIMEOUT:-300}
shards=4
t_start=$(date +%s.%N)
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
say() { echo "test-slurm: $*"; }

work=""
pids=() # daemons started here, in order (names: daemons)
daemons=()
jobs_submitted=()
fail() {
    echo "test-slurm: FAILED: $*" >&2
    exit 1
}

cleanup() {
    local rc=$?
    set +e
    if [[ ${#jobs_submitted[@]} -gt 0 ]] && [[ ${#pids[@]} -gt 0 ]]; then
        scancel "${jobs_submitted[@]}" 2>/dev/null
        for _ in $(seq 50); do
            [[ -z $(squeue -h -o %i 2>/dev/null) ]] && break
            sleep 0.2
        done
    fi
    if [[ $rc -ne 0 && -n $work ]]; then
        for f in "$work"/slurmctld.log "$work"/slurmd.log "$work"/munged.log "$work"/logs/*.log; do
            # A daemon that stopped before opening its log said why on stderr.
            [[ -s $f || ! -s ${f%.log}.stderr ]] || f=${f%.log}.stderr
            [[ -f $f ]] || continue
            echo "---- tail of $f" >&2
            tail -n 15 "$f" >&2
        done
    fi
    # Stop the daemons in reverse order of start, by pid.
    local i
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill -TERM "${pids[i]}" 2>/dev/null
        for _ in $(seq 50); do
            kill -0 "${pids[i]}" 2>/dev/null || break
            sleep 0.1
        done
        kill -KILL "${pids[i]}" 2>/dev/null
        wait "${pids[i]}" 2>/dev/null
    done
    if [[ -n $work ]]; then
        if [[ $rc -eq 0 && ${PSPS_SLURM_KEEP:-0} != 1 ]]; then
            rm -rf "$work"
        else
            echo "test-slurm: files kept in $work" >&2
        fi
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- 1. Slurm and munge
t0=$(now)
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
    ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    [[ $(id -u) -eq 0 ]] || fail "Slurm is not installed and this is not root: apt-get install slurm-wlm munge"
    say "installing slurm-wlm and munge (apt-get)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq || fail "apt-get update"
    apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends slurm-wlm munge >/dev/null ||
        fail "apt-get install slurm-wlm munge"
    say "installed in $(since "$t0") s"
fi
[[ $(id -u) -eq 0 ]] || fail "the daemons run as root here (SlurmUser=root, SlurmdUser=root): run as root"

work=$(mktemp -d "${TMPDIR:-/tmp}/psps-slurm.XXXXXX")
chmod 0755 "$work"
mkdir -p "$work"/{munge,state,spool,logs}
chmod 0711 "$work/munge"

# A private munge: own key, socket and log in $work (the system's, if any, is untouched).
key=$work/munge/munge.key
sock=$work/munge/munge.socket
if [[ ! -f $key ]]; then
    if command -v mungekey >/dev/null; then
        mungekey --create --keyfile="$key" >/dev/null
    else
        dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
    fi
    chmod 0400 "$key"
fi
munged --foreground --force --key-file="$key" --socket="$sock" \
    --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/munged.seed" \
    --log-file="$work/munged.log" 2>>"$work/munged.log" &
pids+=($!) daemons+=(munged)
for _ in $(seq 50); do
    [[ -S $sock ]] && break
    sleep 0.1
done
munge -n -S "$sock" | unmunge -S "$sock" >/dev/null 2>&1 || fail "munged does not answer on $sock"

# Two free TCP ports (the defaults 6817/6818 when free).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
pick_port() {
    local p=$1
    while ! port_free "$p" || [[ $p == "${2:-}" ]]; do p=$((p + 1)); done
    echo "$p"
}
ctld_port=$(pick_port 6817)
d_port=$(pick_port 6818 "$ctld_port")

host=$(hostname -s)
# The node as slurmd sees it (CPUs, sockets, cores, memory), minus the uptime line.
node_line=$(slurmd -C | grep '^NodeName=') || fail "slurmd -C did not describe this node"
node_line=${node_line/NodeName=* CPUs=/NodeName=$host CPUs=}
cpus=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$node_line")

export SLURM_CONF=$work/slurm.conf
cat >"$SLURM_CONF" <<EOF
# Written by scripts/test-slurm.sh: one node, this host, everything in $work.
ClusterName=psps-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock,cred_expire=5
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
JobRequeue=1
MinJobAge=3600
SchedulerParameters=sched_interval=1,bf_interval=1
KillWait=5
SlurmdTimeout=60
InactiveLimit=0
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
cat >"$work/cgroup.conf" <<EOF
# No cgroups on this machine: nothing in slurm.conf uses them.
CgroupPlugin=autodetect
IgnoreSystemd=yes
EOF

slurmctld -D -i -f "$SLURM_CONF" 2>"$work/slurmctld.stderr" &
pids+=($!) daemons+=(slurmctld)
slurmd -D -f "$SLURM_CONF" -N "$host" 2>"$work/slurmd.stderr" &
pids+=($!) daemons+=(slurmd)
up=""
for _ in $(seq 150); do
    for i in "${!pids[@]}"; do
        kill -0 "${pids[i]}" 2>/dev/null || fail "${daemons[i]} (pid ${pids[i]}) exited at start"
    done
    state=$(sinfo -h -N -n "$host" -o %T 2>/dev/null || true)
    if [[ $state == idle ]]; then
        up=yes
        break
    fi
    sleep 0.2
done
[[ -n $up ]] || fail "the node did not come up idle in 30 s (sinfo: ${state:-no answer})"
say "slurm up (${daemons[*]}: pids ${pids[*]}; $cpus CPUs) in $(since "$t0") s, config in $SLURM_CONF"

# ---- 2. the binary, the grid, the local reference
bin=${PSPS_BIN:-${CARGO_TARGET_DIR:-$repo/target}/release/psps}
if [[ ! -x $bin && -z ${PSPS_BIN:-} ]]; then
    say "building psps (cargo build --release --bin psps)"
    cargo build --release --bin psps || fail "cargo build --release --bin psps"
fi
[[ -x $bin ]] || fail "no psps binary at $bin"
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
export PSPS_BIN=$bin

grid=$work/grid.toml
cat >"$grid" <<EOF
# test-slurm.sh: both schedules, two budgets, seeds $seeds on the 2D task.
scene = "feeding-2d"
schedule = ["paper", "pbisect"]
iterations = [6, 10]
seeds = "$seeds"
EOF
expect=() # runs per shard, from `psps sweep --list`
total=0
for k in $(seq "$shards"); do
    expect[k]=$("$bin" sweep --grid "$grid" --shard "$k/$shards" --list --out "$work/unused" | wc -l)
    [[ ${expect[k]} -gt 0 ]] || fail "shard $k/$shards of the grid is empty"
    total=$((total + expect[k]))
done

t0=$(now)
"$bin" sweep --grid "$grid" --jobs "$cpus" --out "$work/local" >"$work/logs/local-sweep.txt" 2>&1 ||
    fail "the local sweep failed (see $work/logs/local-sweep.txt)"
"$bin" merge "$work/local" --out "$work/local/merged" 2>>"$work/logs/local-sweep.txt" ||
    fail "merging the local sweep failed"
sort "$work/local/runs.jsonl" >"$work/local/rows.sorted"
[[ $(wc -l <"$work/local/rows.sorted") -eq $total ]] ||
    fail "the local sweep has $(wc -l <"$work/local/rows.sorted") rows, the grid $total runs"
say "local reference: $total runs (shards 1-$shards: ${expect[*]}) in $(since "$t0") s"

# ---- helpers over the array
submit() { # OUTDIR TAG ARRAY [N]: prints the job id
    local out=$1 tag=$2 array=$3
    shift 3
    sbatch --parsable --array="$array" --cpus-per-task=1 --chdir="$repo" \
        --output="$work/logs/$tag-%A_%a.log" scripts/slurm-sweep.sh "$grid" "$out" "$@" |
        cut -d';' -f1
}

task_states() { # JOBID: lines "TASK STATE EXIT" for every task of the array
    scontrol -o show job "$1" 2>/dev/null |
        sed -n 's/.*ArrayTaskId=\([^ ]*\) .*JobState=\([^ ]*\) .* ExitCode=\([^ ]*\) .*/\1 \2 \3/p'
}

wait_done() { # JOBID...: until none is pending or running, at most $timeout s
    local t0 left ids
    t0=$(date +%s)
    ids=$(IFS=, && echo "$*")
    while :; do
        left=$(squeue -h -j "$ids" -o %i 2>/dev/null | wc -l)
        [[ $left -eq 0 ]] && return 0
        (($(date +%s) - t0 < timeout)) || fail "jobs $* still queued or running after $timeout s"
        sleep 0.5
    done
}

check_ended() { # JOBID STATE TASKS...: each task ended in STATE (with exit 0 if COMPLETED)
    local id=$1 want=$2 t line
    shift 2
    for t in "$@"; do
        line=$(task_states "$id" | awk -v t="$t" '$1 == t { print $2, $3 }')
        if [[ $want == COMPLETED ]]; then
            [[ $line == "COMPLETED 0:0" ]] || fail "task ${id}_$t: expected COMPLETED 0:0, got '${line:-no record}'"
        else
            [[ $line == "$want "* ]] || fail "task ${id}_$t: expected $want, got '${line:-no record}'"
        fi
    done
}

check_against_local() { # OUTDIR TAG: merged summary.csv and rows equal the local ones
    local out=$1 tag=$2 k n
    for k in $(seq "$shards"); do
        n=$(wc -l <"$out/shard-$k/runs.jsonl")
        [[ $n -eq ${expect[$k]} ]] || fail "$tag: shard $k has $n rows, expected ${expect[$k]}"
    done
    "$bin" merge "$out"/shard-* --out "$out/merged" 2>>"$work/logs/$tag-merge.txt" ||
        fail "$tag: psps merge failed (see $work/logs/$tag-merge.txt)"
    sort "$out"/shard-*/runs.jsonl >"$out/rows.sorted"
    cmp -s "$out/rows.sorted" "$work/local/rows.sorted" ||
        fail "$tag: the shards' rows differ from the local sweep's ($(diff "$out/rows.sorted" \
            "$work/local/rows.sorted" | grep -c '^[<>]') lines differ; duplicated or missing runs?)"
    cmp -s "$out/merged/summary.csv" "$work/local/merged/summary.csv" ||
        fail "$tag: summary.csv differs from the local sweep's:
$(diff "$out/merged/summary.csv" "$work/local/merged/summary.csv")"
}

# ---- 3. plain: a 4-task array, merge, compare
t0=$(now)
job=$(submit "$work/plain" plain "1-$shards") || fail "sbatch refused the array"
jobs_submitted+=("$job")
say "plain: submitted array job $job (tasks 1-$shards)"
wait_done "$job"
check_ended "$job" COMPLETED $(seq "$shards")
check_against_local "$work/plain" plain
t_plain=$(since "$t0")
say "plain: PASSED in $t_plain s: $shards tasks COMPLETED, $total rows = local rows, summary.csv = local summary.csv"

# ---- 4. cancel half-way, then requeue (task 2) and resubmit (task 3)
if [[ $mode == all ]]; then
    t0=$(now)
    out=$work/cancel
    job=$(submit "$out" cancel "1-$shards") || fail "sbatch refused the array"
    jobs_submitted+=("$job")
    say "cancel: submitted array job $job (tasks 1-$shards)"

    cancel_midway() { # TASK: waits until its runs.jsonl has some rows, then scancel; prints rows at cancel
        local t=$1 rows=0 t0 state
        local f=$out/shard-$t/runs.jsonl
        t0=$(date +%s)
        while :; do
            [[ -f $f ]] && rows=$(wc -l <"$f")
            ((rows >= 20)) && break
            (($(date +%s) - t0 < timeout)) || fail "cancel: task ${job}_$t wrote no rows in $timeout s"
            sleep 0.05
        done
        scancel "${job}_$t" || fail "scancel ${job}_$t"
        for _ in $(seq 100); do
            state=$(task_states "$job" | awk -v t="$t" '$1 == t { print $2 }')
            [[ $state == CANCELLED ]] && break
            sleep 0.1
        done
        [[ $state == CANCELLED ]] || fail "cancel: task ${job}_$t is $state after scancel, not CANCELLED"
        rows=$(wc -l <"$f")
        ((rows < expect[t])) ||
            fail "cancel: task ${job}_$t had finished its $rows runs before the cancel reached it (grid too small here: raise PSPS_SLURM_SEEDS)"
        echo "$rows"
    }

    resumed_from() { # LOG: the "already in" count of the last sweep start in a task log
        sed -n 's/^sweep: [0-9]* runs in shard [^,]*, \([0-9]*\) already in .*/\1/p' "$1" | tail -n 1
    }

    rows2=$(cancel_midway 2)
    say "cancel: task ${job}_2 cancelled with $rows2 of ${expect[2]} rows written; requeueing it"
    scontrol requeue "${job}_2" || fail "scontrol requeue ${job}_2"
    rows3=$(cancel_midway 3)
    say "cancel: task ${job}_3 cancelled with $rows3 of ${expect[3]} rows written; submitting it again"
    job3=$(submit "$out" resubmit 3 "$shards") || fail "sbatch refused the resubmission of task 3"
    jobs_submitted+=("$job3")
    wait_done "$job" "$job3"
    check_ended "$job" COMPLETED 1 2 4
    check_ended "$job" CANCELLED 3
    check_ended "$job3" COMPLETED 3
    from2=$(resumed_from "$work/logs/cancel-${job}_2.log")
    from3=$(resumed_from "$work/logs/resubmit-${job3}_3.log")
    [[ -n $from2 && $from2 -ge $rows2 && $from2 -lt ${expect[2]} ]] ||
        fail "cancel: the requeued task 2 did not resume from the $rows2 rows it had (its log: '${from2:-no start line}' already done)"
    [[ -n $from3 && $from3 -ge $rows3 && $from3 -lt ${expect[3]} ]] ||
        fail "cancel: the resubmitted task 3 did not resume from the $rows3 rows it had (its log: '${from3:-no start line}' already done)"
    check_against_local "$out" cancel
    t_cancel=$(since "$t0")
    say "cancel: PASSED in $t_cancel s: task 2 requeued resumed at $from2/${expect[2]}, task 3 resubmitted resumed at $from3/${expect[3]}; rows and summary.csv = local"
fi

say "all passed in $(since "$t_start") s"
