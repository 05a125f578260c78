"""Rollout throughput from Python threads (the GIL is released during a rollout) and the cost
of a rollout from Python against the same rollout in the CLI (`psps eval`).

    python python/examples/bench_rollouts.py [--rollouts 4] [--repeat 3]

Prints: rollouts per minute with 1 and 2 threads (ThreadPoolExecutor) and their ratio (the aim:
>= 1.6x on two free cores); the median wall time of one demo rollout called from Python (the
call, around it), the rollout's own wall time inside it, and `psps eval --json`'s wall_time_s for
the same rollout (the aim: Python within 2% of the CLI). Needs two idle cores to mean anything.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import psps_bench as pb


def throughput(task, trajs, threads):
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=threads) as ex:
        results = list(ex.map(task.rollout, trajs))
    dt = time.perf_counter() - t0
    assert all(r["valid"] for r in results)
    return len(trajs) / dt * 60.0, dt


def psps_binary():
    for c in (os.environ.get("PSPS_BIN"), shutil.which("psps"),
              os.environ.get("CARGO_TARGET_DIR") and str(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "psps")):
        if c and Path(c).is_file():
            return c
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rollouts", type=int, default=4, help="rollouts per throughput measurement")
    ap.add_argument("--repeat", type=int, default=3, help="single rollouts timed per side")
    args = ap.parse_args()

    task = pb.RiceServing()
    demo = task.demo
    cands = [task.candidate(0.02 * (i + 1)) for i in range(args.rollouts)]
    task.rollout(demo)  # settles the pile once (shared by every later rollout)

    one, t1 = throughput(task, cands, 1)
    two, t2 = throughput(task, cands, 2)
    print(f"throughput: {one:.1f} rollouts/min with 1 thread ({t1:.1f} s), {two:.1f} with 2 "
          f"({t2:.1f} s): {two / one:.2f}x")

    exe = psps_binary()
    py_outer, py_inner, cli = [], [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r = task.rollout(demo)
        py_outer.append(time.perf_counter() - t0)
        py_inner.append(r["wall_time_s"])
        if exe:
            p = subprocess.run([exe, "eval", "--json"], check=True, capture_output=True, text=True)
            cli.append(json.loads(p.stdout)["wall_time_s"])
    mo, mi = statistics.median(py_outer), statistics.median(py_inner)
    print(f"one demo rollout from Python: {mo:.3f} s (median of {args.repeat}; the rollout itself "
          f"{mi:.3f} s: binding overhead {100 * (mo / mi - 1):+.2f}%)")
    if cli:
        mc = statistics.median(cli)
        print(f"the same rollout in `psps eval`: {mc:.3f} s: Python {100 * (mo / mc - 1):+.2f}% against the CLI")
    else:
        print("no psps binary found (PSPS_BIN, PATH, CARGO_TARGET_DIR): CLI comparison skipped")


if __name__ == "__main__":
    main()
