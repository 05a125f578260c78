"""search(): Python teachers and schedules, the CLI's run reproduced, errors."""

import json
import traceback

import numpy as np
import pandas
import pytest

import psps_bench as pb


class PaperSchedule:
    """Algorithm 1, written here independently of the library."""

    def __init__(self, delta0, growth=2.0):
        self.delta0, self.growth, self.lo, self.hi = delta0, growth, 0.0, None

    def next_delta(self, history):
        if not history:
            return self.delta0
        last, _ = history[-1]
        return last * self.growth if self.hi is None else self.lo + 0.5 * (self.hi - self.lo)

    def observe(self, delta, success):
        if success:
            self.lo = delta
        else:
            self.hi = delta


def toy_demo():
    t = np.linspace(0.0, 1.0, 40)
    rng = np.random.default_rng(3)
    q = np.stack([np.sin(2 * t), t], axis=1) + 0.01 * rng.standard_normal((40, 2))
    return pb.Trajectory.from_numpy(t, ["a", "b"], q)


def below(threshold):
    return lambda cand, query: query.delta <= threshold


def test_paper_schedule_finds_the_papers_sequence():
    r = pb.search(below(0.151), toy_demo(), delta0=0.1)
    assert r["deltas"] == pytest.approx([0.1, 0.2, 0.15, 0.175, 0.1625, 0.15625], rel=1e-15)
    assert r["successes"] == [True, False, True, False, False, False]
    lo, hi = r["bracket"]
    assert (lo, hi) == pytest.approx((0.15, 0.15625), rel=1e-15)
    assert r["bracket"] == (r["deltas"][2], r["deltas"][5]) and r["bracket"].hi == hi
    assert r["learned_delta"] == r["deltas"][2]
    assert r["learned"] == r["candidates"][2]
    assert r["learned_hash"] == r["learned"].content_hash


def test_the_result_is_a_dataframe_as_is():
    r = pb.search(below(0.151), toy_demo(), delta0=0.1)
    df = pandas.DataFrame(r)
    assert len(df) == 6
    assert list(df["deltas"]) == r["deltas"] and list(df["successes"]) == r["successes"]
    assert df["costs"].dtype == np.float64 and np.isnan(df["masses"]).all()
    # the learned cost is the fd roughness of the learned trajectory
    assert r["learned_cost"] == r["learned"].fd_roughness
    assert r["cost_ratio"] == r["demo_cost"] / r["learned_cost"]


def test_a_python_schedule_reproduces_the_builtin_one():
    demo = toy_demo()
    a = pb.search(below(0.13), demo, delta0=0.05, iterations=7)
    b = pb.search(below(0.13), demo, schedule=PaperSchedule(0.05), delta0=0.05, iterations=7)
    assert b["deltas"] == a["deltas"] and b["successes"] == a["successes"]
    assert b["candidate_ids"] == a["candidate_ids"] and b["learned_hash"] == a["learned_hash"]
    assert b["bracket"] == a["bracket"]
    assert b["schedule"] == "python:PaperSchedule"


def test_a_python_schedule_reproduces_the_cli_run(psps, root, tmp_path):
    """`psps run --scene feeding-2d`; its recorded verdicts then answer the Python search, which
    must ask for exactly the same candidates (bit for bit: the ids are content hashes)."""
    out = tmp_path / "run"
    psps("run", "--scene", "feeding-2d", "--out", out)
    summary = json.loads((out / "summary.json").read_text())
    records = [json.loads(l) for l in (out / "verdicts.jsonl").read_text().splitlines()]
    by_id = {rec["candidate_id"]: rec["success"] for rec in records}
    demo = pb.Trajectory.read(root / "assets" / "demos" / "feeding-2d.csv")
    assert demo.content_hash == summary["demo_hash"]

    def replay(cand, query):
        return by_id[cand.content_hash]

    r = pb.search(replay, demo, schedule=PaperSchedule(summary["config"]["delta0"]),
                  delta0=summary["config"]["delta0"])
    assert r["deltas"] == summary["deltas"]
    assert r["successes"] == summary["successes"]
    assert r["learned_hash"] == summary["learned_hash"]
    assert list(r["bracket"]) == summary["bracket"]
    assert r["learned_cost"] == summary["learned_cost"]


def test_failure_times_and_verdicts_reach_the_search():
    seen = []

    def teacher(cand, query):
        seen.append((query.iteration, query.delta, len(cand)))
        if query.delta > 0.12:
            return pb.Verdict(False, failure_times=[0.5], measurements={"score": query.delta}, reason="too far")
        return (True, [])

    demo = toy_demo()
    r = pb.search(teacher, demo, delta0=0.1, iterations=3, feedback="temporal")
    assert seen == [(0, 0.1, 40), (1, 0.2, 40), (2, 0.1 + 0.5 * (0.2 - 0.1), 40)]
    assert r["failure_times"][1] == [0.5] and r["reasons"][1] == "too far"
    assert r["verdicts"][1].measurements == {"score": 0.2}
    # temporal feedback raised the weights near t = 0.5: the third candidate differs from the one
    # the same delta gives without feedback
    plain = pb.search(teacher, demo, delta0=0.1, iterations=3)
    assert r["candidate_ids"][2] != plain["candidate_ids"][2]
    assert r["candidate_ids"][:2] == plain["candidate_ids"][:2]


class Boom(Exception):
    pass


def test_an_exception_in_the_teacher_propagates_unchanged():
    calls = []

    def teacher(cand, query):
        calls.append(query.iteration)
        if query.iteration == 2:
            raise Boom("the teacher broke")
        return True

    with pytest.raises(Boom, match="the teacher broke") as e:
        pb.search(teacher, toy_demo(), delta0=0.1)
    assert calls == [0, 1, 2]
    frames = [f.name for f in traceback.extract_tb(e.value.__traceback__)]
    assert frames[-1] == "teacher"


def test_an_exception_in_the_schedule_propagates_unchanged():
    class Bad(PaperSchedule):
        def observe(self, delta, success):
            raise KeyError("observe failed")

    with pytest.raises(KeyError, match="observe failed"):
        pb.search(below(1.0), toy_demo(), schedule=Bad(0.1), delta0=0.1)

    class BadDelta(PaperSchedule):
        def next_delta(self, history):
            return "large"

    with pytest.raises(TypeError):
        pb.search(below(1.0), toy_demo(), schedule=BadDelta(0.1), delta0=0.1)


def test_a_teacher_returning_nonsense_is_a_type_error():
    with pytest.raises(TypeError, match="bool, \\(bool, failure_times\\) or a Verdict"):
        pb.search(lambda c, q: None, toy_demo(), delta0=0.1)


def test_a_schedule_returning_none_stops():
    class Two(PaperSchedule):
        def next_delta(self, history):
            return None if len(history) == 2 else super().next_delta(history)

    r = pb.search(below(1.0), toy_demo(), schedule=Two(0.1), delta0=0.1)
    assert r["deltas"] == [0.1, 0.2]
    assert r["bracket"] == (0.2, None)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"growth": 1.0}, "--growth: must be a finite number greater than 1, got 1"),
        ({"iterations": 0}, "--iterations: must be at least 1"),
        ({"delta0": -1.0}, "--delta0"),
        ({"split": 1.5}, "--split: must be strictly between 0 and 1, got 1.5"),
        ({"feedback": "sometimes"}, "--feedback: expected `none` or `temporal`, found `sometimes`"),
        ({"feedback_gain": 0.5}, "--feedback-gain"),
        ({"schedule": "fast"}, "schedule: expected"),
        ({"schedule": object()}, "has no `next_delta`"),
        ({"endpoint_weight": -3.0}, "--endpoint-weight"),
    ],
)
def test_bad_input_raises_value_error(kwargs, message):
    kw = {"delta0": 0.1, **kwargs}
    with pytest.raises(ValueError) as e:
        pb.search(below(1.0), toy_demo(), **kw)
    assert message in str(e.value)


def test_cli_messages_for_bad_schedule_parameters(psps):
    for flag, value in [("--growth", "1"), ("--split", "1.5"), ("--iterations", "0")]:
        p = psps("run", "--scene", "feeding-2d", flag, value, "--out", "/nonexistent/x", check=False)
        assert p.returncode == 2
        kw = {flag[2:]: float(value) if flag != "--iterations" else int(value)}
        with pytest.raises(ValueError) as e:
            pb.search(below(1.0), toy_demo(), delta0=5.0, **kw)
        assert p.stderr.strip() == f"error: {e.value}"


def test_no_delta0_without_a_task_is_value_error():
    with pytest.raises(ValueError, match="--delta0"):
        pb.search(below(1.0), toy_demo())


def test_teacher_must_be_callable():
    with pytest.raises(ValueError, match="teacher: expected a task \\(RiceServing, FeedingTwoD\\), a Teacher or a callable"):
        pb.search(42, toy_demo(), delta0=0.1)
