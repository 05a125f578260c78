#!/usr/bin/env python3
"""The outer flank of a `psps calibrate` heap, from its calibrate.json.

psps calibrate (before 2026-12-18) fitted its flank to every profile bin between 20% and 80% of the heap's height;
a dip at the funnel's axis (inside the peak) falls in that height range too and drags the
slope down (the full 3000-clump rice-clump pour: 22.6 deg). This refits the same least-squares
line to the bins outside the peak only.

Usage: python3 scripts/outer_flank.py DIR/calibrate.json [...]
"""
import json
import math
import sys

for path in sys.argv[1:]:
    j = json.load(open(path))
    r = j["radius_m"]
    rep = j["repose"]
    prof = rep["profile"]
    base = 2 * r
    hmax = max(h for _, h in prof) - base
    peak = max(range(len(prof)), key=lambda i: prof[i][1])
    pts = [(x, h) for i, (x, h) in enumerate(prof) if i > peak and 0.2 * hmax <= h - base <= 0.8 * hmax]
    if len(pts) < 3:
        print(f"{path}: fewer than 3 outer bins")
        continue
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    b = sum((p[0] - mx) * (p[1] - my) for p in pts) / sum((p[0] - mx) ** 2 for p in pts)
    shipped = rep["angle_deg"]
    print(
        f"{path}: outer flank {math.degrees(math.atan(-b)):.1f} deg over {n} bins; "
        f"psps calibrate's fit {shipped:.1f} deg; cone {rep['cone_angle_deg']:.1f} deg"
    )
