"""run(..., out=) writes what `psps run` writes: it is the CLI's code, from the same flags."""

import json

import pytest

import psps_bench as pb


def strip_varying(summary):
    """summary.json without what differs between two identical runs: wall times, the out folder."""
    s = dict(summary)
    for k in ("wall_time_s", "settle_wall_time_s", "realtime_factor", "rollouts"):
        s.pop(k, None)
    s["iterations"] = [dict(it, measurements={k: v for k, v in it["measurements"].items() if k != "wall_time_s"})
                       for it in s["iterations"]]
    return s


def verdict_lines(path):
    recs = [json.loads(l) for l in path.read_text().splitlines()]
    for r in recs:
        r.pop("timestamp", None)
        r.get("measurements", {}).pop("wall_time_s", None)
    return recs


def test_run_feeding_2d_writes_the_cli_records(psps, tmp_path):
    cli, py = tmp_path / "cli", tmp_path / "py"
    psps("run", "--scene", "feeding-2d", "--delta0", "4", "--iterations", "5", "--out", cli)
    r = pb.run("feeding-2d", out=py, delta0=4.0, iterations=5)
    a = json.loads((cli / "summary.json").read_text())
    b = json.loads((py / "summary.json").read_text())
    assert strip_varying(a) == strip_varying(b)
    assert (cli / "iterations.csv").read_text() == (py / "iterations.csv").read_text()
    assert (cli / "learned.csv").read_text() == (py / "learned.csv").read_text()
    assert verdict_lines(cli / "verdicts.jsonl") == verdict_lines(py / "verdicts.jsonl")
    assert r["history"]["deltas"] == a["deltas"] and r["learned"].content_hash == a["learned_hash"]


def test_run_rice_serving_writes_summary_verdicts_and_recording(psps, tmp_path):
    cli, py = tmp_path / "cli", tmp_path / "py"
    psps("run", "--iterations", "1", "--out", cli)
    pb.run(out=py, iterations=1)
    a = json.loads((cli / "summary.json").read_text())
    b = json.loads((py / "summary.json").read_text())
    assert strip_varying(a) == strip_varying(b)
    assert a["masses_g"] == b["masses_g"] and len(a["masses_g"]) == 1
    assert verdict_lines(cli / "verdicts.jsonl") == verdict_lines(py / "verdicts.jsonl")
    rrd = py / "run.rrd"
    assert rrd.stat().st_size > 10_000 and rrd.read_bytes()[:4] == (cli / "run.rrd").read_bytes()[:4]


def test_run_bad_flags_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="--growth: must be a finite number greater than 1"):
        pb.run("feeding-2d", out=tmp_path / "x", growth=1.0)
    with pytest.raises(ValueError, match="--no-such-flag"):
        pb.run("feeding-2d", out=tmp_path / "x", no_such_flag=3)
    with pytest.raises(ValueError, match="out: give the folder"):
        pb.run("feeding-2d")
