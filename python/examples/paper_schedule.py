"""Algorithm 1 of the paper written as a Python schedule, run against the rice-serving scale
oracle, and checked against `psps run` with the same settings: the same deltas, the same
verdicts and the same learned trajectory (its content hash).

    python python/examples/paper_schedule.py [--scene rice-serving] [--iterations 6]

`psps run` is the binary at $PSPS_BIN, on PATH or in $CARGO_TARGET_DIR/release; without one it
is `psps_bench.run` (the CLI's own code, called in process). About 2 x 21 s on one core.
"""

import argparse
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import psps_bench as pb


class Algorithm1:
    """The paper's schedule: delta0 first; x growth while every answer was a success; once a
    failure is known, the next delta splits the bracket [lo, hi] (0.5: bisection)."""

    def __init__(self, delta0, growth=2.0, split=0.5):
        self.delta0, self.growth, self.split = delta0, growth, split
        self.lo, self.hi = 0.0, None

    def next_delta(self, history):
        if not history:
            return self.delta0
        last_delta, _ = history[-1]
        if self.hi is None:
            return last_delta * self.growth
        return self.lo + self.split * (self.hi - self.lo)

    def observe(self, delta, success):
        if success:
            self.lo = delta
        else:
            self.hi = delta

    def bracket(self):
        return self.lo, self.hi


def psps_binary():
    for c in (os.environ.get("PSPS_BIN"), shutil.which("psps"),
              os.environ.get("CARGO_TARGET_DIR") and str(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "psps")):
        if c and Path(c).is_file():
            return c
    return None


def cli_summary(scene, iterations, out):
    exe = psps_binary()
    if exe:
        subprocess.run([exe, "run", "--scene", scene, "--iterations", str(iterations), "--out", str(out)],
                       check=True, stdout=subprocess.DEVNULL)
    else:
        pb.run(scene, out=out, iterations=iterations)
    return json.loads((Path(out) / "summary.json").read_text()), exe or "psps_bench.run"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="rice-serving")
    ap.add_argument("--iterations", type=int, default=6)
    args = ap.parse_args()

    task = pb.RiceServing(args.scene)
    r = pb.search(task, schedule=Algorithm1(task.delta0), iterations=args.iterations)
    with tempfile.TemporaryDirectory() as d:
        summary, who = cli_summary(args.scene, args.iterations, Path(d) / "run")

    print(f"{'iter':>4} {'delta (rad)':>12} {'verdict':>8} {'mass (g)':>9}   (psps run: {who})")
    for i, (delta, ok, m) in enumerate(zip(r["deltas"], r["successes"], r["masses"])):
        print(f"{i:>4} {delta:>12.6g} {'ok' if ok else 'fail':>8} {m:>9.2f}")
    print(f"bracket {r['bracket']}, learned {r['learned_hash']}, roughness x{r['cost_ratio'] or float('nan'):.1f}")

    assert r["deltas"] == summary["deltas"], (r["deltas"], summary["deltas"])
    assert r["successes"] == summary["successes"], (r["successes"], summary["successes"])
    assert r["learned_hash"] == summary["learned_hash"], (r["learned_hash"], summary["learned_hash"])
    print("same deltas, verdicts and learned trajectory as psps run")


if __name__ == "__main__":
    main()
