"""load_run / load_sweep read back what the CLI wrote."""

import json

import pandas
import pytest

import psps_bench as pb


def test_load_run_reads_a_cli_run(psps, tmp_path):
    out = tmp_path / "run"
    psps("run", "--scene", "feeding-2d", "--out", out)
    run = pb.load_run(out)
    summary = json.loads((out / "summary.json").read_text())
    assert run["summary"] == summary
    assert run["history"]["deltas"] == summary["deltas"]
    assert run["history"]["successes"] == summary["successes"]
    assert run["bracket"] == tuple(summary["bracket"])
    assert run["learned"].content_hash == summary["learned_hash"]
    df = pandas.DataFrame(run["history"])
    assert len(df) == len(summary["deltas"])
    assert len(run["verdicts"]) == len(summary["deltas"])
    for rec, delta in zip(run["verdicts"], summary["deltas"]):
        assert rec["delta"] == delta
        assert rec["candidate"].content_hash == rec["candidate_id"]


def test_load_run_of_a_folder_without_a_run_is_value_error(tmp_path):
    with pytest.raises(ValueError, match="no summary.json"):
        pb.load_run(tmp_path)


def test_load_sweep_reads_a_cli_sweep(psps, tmp_path):
    out = tmp_path / "sweep"
    psps("sweep", "--scene", "feeding-2d", "--delta0", "2.5,5", "--seeds", "0..2",
         "--iterations", "3", "--jobs", "1", "--out", out)
    sw = pb.load_sweep(out)
    rows = [json.loads(l) for l in (out / "runs.jsonl").read_text().splitlines()]
    assert len(sw["runs"]) == len(rows) == 4
    assert sorted(r["id"] for r in sw["runs"]) == sorted(r["id"] for r in rows)
    by_id = {r["id"]: r for r in rows}
    for r in sw["runs"]:
        assert r["deltas"] == by_id[r["id"]]["result"]["deltas"]
        assert r["delta0"] == by_id[r["id"]]["params"]["delta0"]
    df = pandas.DataFrame(sw["runs"])
    assert set(df["delta0"]) == {2.5, 5.0}
    assert sw["summary_csv"].count("\n") >= 3  # header + one row per schedule


def test_load_sweep_of_a_folder_without_runs_is_value_error(tmp_path):
    with pytest.raises(ValueError, match="runs.jsonl"):
        pb.load_sweep(tmp_path)
