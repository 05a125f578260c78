"""Reading back what `psps run` and `psps sweep` (or a run from Python with ``out=``) wrote.

The files are parsed by the CLI's own readers (``psps compare``'s for verdicts.jsonl, ``psps
merge``'s for runs.jsonl), so a broken file raises ValueError with the CLI's message.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Union

from . import _native
from ._native import Trajectory

_Path = Union[str, "os.PathLike[str]"]

#: The per-iteration columns of ``load_run(...)["history"]``, named as in ``search``'s result.
_HISTORY = {
    "iteration": "iteration",
    "deltas": "delta",
    "successes": "success",
    "costs": "cost",
    "fd_costs": "fd_cost",
    "distances": "distance",
    "budgets": "budget",
    "lambdas": "lambda",
    "failure_times": "failure_times",
    "reasons": "reason",
}


def load_run(path: _Path) -> dict[str, Any]:
    """The records of a run folder (``psps run --out DIR``): a dict with ``summary`` (summary.json
    as written), ``history`` (one list per iteration, the column names of ``search``'s result, so
    ``pandas.DataFrame(run["history"])`` is the iteration table; ``masses`` in g, NaN where none
    was measured), ``verdicts`` (every verdicts.jsonl record, its ``candidate`` a ``Trajectory``),
    ``learned`` (learned.csv) and ``bracket`` (lo, hi; hi None if no failure)."""
    d = Path(path)
    summary_file = d / "summary.json"
    try:
        summary = json.loads(summary_file.read_text())
    except FileNotFoundError:
        raise ValueError(f"{summary_file}: no summary.json here (expected the --out folder of a `psps run`)") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{summary_file}: not JSON: {e}") from None
    its = summary.get("iterations", [])
    history = {col: [it[key] for it in its] for col, key in _HISTORY.items()}
    history["masses"] = [it.get("measurements", {}).get("target_mass_g", float("nan")) for it in its]
    verdicts = []
    vfile = d / "verdicts.jsonl"
    if vfile.exists():
        for rec in json.loads(_native.read_verdicts(vfile)):
            if rec.get("candidate") is not None:
                rec["candidate"] = Trajectory.from_json(json.dumps(rec["candidate"]), str(vfile))
            verdicts.append(rec)
    learned_file = d / "learned.csv"
    lo, hi = summary["bracket"]
    return {
        "summary": summary,
        "history": history,
        "verdicts": verdicts,
        "learned": Trajectory.read(learned_file) if learned_file.exists() else None,
        "bracket": (lo, hi),
    }


def load_sweep(path: _Path) -> dict[str, Any]:
    """The rows of a sweep folder (``psps sweep --out DIR``): a dict with ``runs`` (one flat dict
    per finished run: ``id``, its parameters and its results, as ``runs.jsonl`` holds them; a
    half-written last line is left out; ``pandas.DataFrame(sweep["runs"])`` is the table) and
    ``summary_csv`` (the text ``psps merge`` writes to summary.csv: one row per schedule)."""
    rows_json, summary_csv = _native.read_sweep(Path(path))
    runs = []
    for row in json.loads(rows_json):
        flat = {"id": row["id"]}
        flat.update(row["params"])
        flat.update(row["result"])
        runs.append(flat)
    return {"runs": runs, "summary_csv": summary_csv}


def run(scene: str = "rice-serving", out: _Path | None = None, **flags: Any) -> dict[str, Any]:
    """``psps run --scene SCENE --out OUT`` with ``flags`` as its options (``delta0=0.05`` is
    ``--delta0 0.05``, ``skip_precheck=True`` is ``--skip-precheck``; see ``psps run --help``).

    The CLI's own code runs (with the GIL released), so ``out`` gets exactly the records ``psps
    run`` writes (summary.json, iterations.csv, learned.csv, verdicts.jsonl, run.rrd for
    rice-serving, the figures). Returns ``load_run(out)``. Bad input raises ValueError with the
    CLI's message."""
    _native.run_cli(scene, None if out is None else Path(out), **flags)
    return load_run(out)
