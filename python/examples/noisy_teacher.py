"""A teacher callable that wraps the task's oracle with noise (each verdict flipped with
probability p, seeded), in a short sweep: the paper's schedule against probabilistic bisection
over a few seeds on feeding-2d.

    python python/examples/noisy_teacher.py [--p 0.15] [--seeds 8] [--iterations 10]
"""

import argparse
import random
import statistics

import psps_bench as pb


class NoisyTeacher:
    """The oracle's verdict, flipped with probability `p` (a seeded draw per query)."""

    def __init__(self, task, p, seed):
        self.task, self.p, self.rng = task, p, random.Random(seed)
        self.name = f"noisy(p={p},seed={seed})"

    def __call__(self, candidate, query):
        truth = self.task.judge(candidate).success
        return truth != (self.rng.random() < self.p)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--p", type=float, default=0.15)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=10)
    args = ap.parse_args()

    task = pb.FeedingTwoD()
    truth = pb.search(task, iterations=args.iterations)  # the noiseless answer
    lo, hi = truth["bracket"]
    print(f"noiseless paper schedule: bracket [{lo}, {hi}] px")
    rows = []
    for schedule in ("paper", "pbisect"):
        for seed in range(args.seeds):
            r = pb.search(NoisyTeacher(task, args.p, seed), task.demo, schedule=schedule,
                          delta0=task.delta0, iterations=args.iterations)
            rows.append({"schedule": schedule, "seed": seed, "learned_delta": r["learned_delta"] or 0.0,
                         "ratio": r["cost_ratio"] or 1.0,
                         "truly_ok": task.judge(r["learned"]).success})
    for schedule in ("paper", "pbisect"):
        rs = [r for r in rows if r["schedule"] == schedule]
        print(f"{schedule:>8}: learned delta {statistics.mean(r['learned_delta'] for r in rs):6.2f} px "
              f"(sd {statistics.pstdev(r['learned_delta'] for r in rs):5.2f}), roughness ratio "
              f"{statistics.median(r['ratio'] for r in rs):8.1f} (median), learned trajectory "
              f"truly succeeds in {sum(r['truly_ok'] for r in rs)}/{len(rs)} runs")


if __name__ == "__main__":
    main()
