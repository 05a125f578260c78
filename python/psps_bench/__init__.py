"""psps-bench from Python: PSPS (Parameterized Similar Path Search) against simulated feeding tasks.

The computations are the Rust library's (the same functions the ``psps`` CLI calls); this package
converts types. Units: times in s, joint values in rad (rice-serving) or px (feeding-2d), masses in g.

- ``Trajectory``: waypoints to and from numpy arrays and the CLI's CSV / JSON files.
- ``smooth(demo, delta)``: the inner step, bit for bit ``psps smooth``.
- ``RiceServing(...)``, ``FeedingTwoD(...)``: the tasks (scene, demo, oracle); ``.rollout``,
  ``.judge``, ``.precheck`` with the GIL released.
- ``Teacher(task, "flip:p=0.1", trials=1, seed=None)``: the task's oracle or a simulated person
  (``noisy``, ``flip``, ``strict``, ``lenient``, ``myopic``, ``fitted:FILE``), as ``psps run --teacher``.
- ``search(teacher, demo, ...)``: Algorithm 1 with a task, a ``Teacher`` or a Python teacher, and a
  built-in schedule (``"paper"``, ``"pbisect"``, ``"majority"``) or your own.
- ``run(scene, out=dir, **flags)``: ``psps run`` itself, its records in ``dir``.
- ``load_run(dir)``, ``load_sweep(dir)``: what ``psps run`` / ``psps sweep`` wrote, read back.
"""

from ._native import (
    Bracket,
    Candidate,
    FeedingTwoD,
    Query,
    RiceServing,
    Teacher,
    Trajectory,
    Verdict,
    __version__,
    search,
    smooth,
)
from .records import load_run, load_sweep, run

__all__ = [
    "Bracket",
    "Candidate",
    "FeedingTwoD",
    "Query",
    "RiceServing",
    "Teacher",
    "Trajectory",
    "Verdict",
    "__version__",
    "load_run",
    "load_sweep",
    "run",
    "search",
    "smooth",
]
