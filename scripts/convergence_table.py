#!/usr/bin/env python3
"""The convergence study's table (issue 15), from a sweep folder of scenes/sweeps/convergence.toml.

For each setup (the grid's scenes, in its order) and pile seed: the demonstration's delivered grams
(`demo_mass_g`, recorded by `psps sweep` on rice-serving) and the learned bracket; then the mean
grams against the bundled setup's, and how far each seed's learned delta lies from the bundled
setup's on the same seed, in final bisection steps (the width of the final bracket).

Usage: python3 scripts/convergence_table.py OUT_DIR   (after `psps sweep --grid
scenes/sweeps/convergence.toml --out OUT_DIR`). Prints a Markdown table. Exit 2 if the folder has
no runs.jsonl or a run has no demo_mass_g (a sweep of an older psps).
"""
import json
import sys
from collections import OrderedDict


def main(out):
    try:
        lines = open(f"{out}/runs.jsonl").read().splitlines()
    except OSError as e:
        print(f"error: {out}/runs.jsonl: {e.strerror}", file=sys.stderr)
        return 2
    setups = OrderedDict()
    for n, line in enumerate(lines, 1):
        row = json.loads(line)
        p, r = row["params"], row["result"]
        if r.get("error"):
            print(f"error: {out}/runs.jsonl line {n}: run {row['id']} failed: {r['error']}", file=sys.stderr)
            return 2
        if r.get("demo_mass_g") is None:
            print(f"error: {out}/runs.jsonl line {n}: run {row['id']} has no demo_mass_g", file=sys.stderr)
            return 2
        setups.setdefault(p["scene"], {})[p["seed"]] = r
    try:
        grid = json.load(open(f"{out}/grid.json"))
        order = grid.get("grid", {}).get("scene") or list(setups)
        order = [order] if isinstance(order, str) else order
    except (OSError, ValueError):
        order = list(setups)
    order = [s for s in order if s in setups] + [s for s in setups if s not in order]
    base = setups[order[0]]
    base_mean = sum(r["demo_mass_g"] for r in base.values()) / len(base)
    print("| setup | demo delivers, seeds " + " / ".join(str(s) for s in sorted(base)) +
          " (g) | mean | vs bundled | learned bracket (rad), per seed | learned delta vs bundled, same seed (final steps) |")
    print("|---|---|---|---|---|---|")
    worst_steps = 0.0
    by_axis = OrderedDict()  # the file name before its first '-': radius, rate, friction
    for name in order:
        runs = setups[name]
        seeds = sorted(runs)
        grams = [runs[s]["demo_mass_g"] for s in seeds]
        mean = sum(grams) / len(grams)
        rel = (mean - base_mean) / base_mean
        brackets = []
        steps = []
        for s in seeds:
            r = runs[s]
            hi = r["bracket_hi"]
            brackets.append(f"[{r['bracket_lo']:.5g}, {hi:.5g}]" if hi is not None else f"[{r['bracket_lo']:.5g}, -]")
            b = base.get(s)
            if b is not None and hi is not None and b["bracket_hi"] is not None:
                step = hi - r["bracket_lo"]
                steps.append(abs((r["best_delta"] or 0.0) - (b["best_delta"] or 0.0)) / step)
        worst_steps = max([worst_steps] + steps)
        if name != order[0]:
            axis = name.rsplit("/", 1)[-1].split("-", 1)[0]
            by_axis[axis] = max(by_axis.get(axis, 0.0), abs(rel))
        label = "bundled" if name == order[0] else name
        print(f"| {label} | " + " / ".join(f"{g:.2f}" for g in grams) +
              f" | {mean:.2f} | {'-' if name == order[0] else f'{100 * rel:+.0f}%'} | " +
              " ".join(brackets) + " | " + " / ".join(f"{x:.0f}" for x in steps) + " |")
    print()
    print(f"largest move of the learned delta from the bundled setup's on the same pile: {worst_steps:.0f} "
          "final bisection steps (goal: at most 1)")
    print("largest change of the demo's mean grams: " +
          ", ".join(f"{axis} {100 * g:.0f}%" for axis, g in by_axis.items()) + " (goal: 15% across grain sizes)")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: python3 scripts/convergence_table.py OUT_DIR  (the --out folder of "
              "`psps sweep --grid scenes/sweeps/convergence.toml`)", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
