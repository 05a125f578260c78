#!/usr/bin/env python3
"""Writes scenes/sweeps/example-person.jsonl: the bundled example verdict file of the `fitted`
teacher in scenes/sweeps/rice-schedules.toml. A simulated person, not a real one: 40 verdicts on
candidates delivering a fraction x of the demo's 23.26 g (x evenly spaced from 0.2 to 1.0), each a
success with probability 1 / (1 + exp(-12 (x - 0.55))) (a person who wants a little more than the
oracle's half, and is unsure near it), drawn with Python's random.Random(14). The records carry the
masses, so `--teacher fitted:FILE` fits them without re-judging candidates."""
import json
import math
import random
import sys

DEMO_G = 23.264828776710186
rng = random.Random(14)
out = sys.argv[1] if len(sys.argv) > 1 else "scenes/sweeps/example-person.jsonl"
with open(out, "w") as f:
    for i in range(40):
        x = 0.2 + 0.8 * i / 39
        p = 1.0 / (1.0 + math.exp(-12.0 * (x - 0.55)))
        ok = rng.random() < p
        rec = {
            "scene": "rice-serving",
            "candidate_id": f"{i:016x}",
            "iteration": i,
            "delta": 0.0,
            "success": ok,
            "teacher": "example person (simulated: logistic, midpoint 0.55, slope 12)",
            "measurements": {"target_mass_g": round(DEMO_G * x, 6), "demo_mass_g": DEMO_G},
        }
        f.write(json.dumps(rec) + "\n")
