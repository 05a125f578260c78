"""The tasks: FeedingTwoD and RiceServing (the lead's task object), their oracles, rollouts,
pre-check, searches against the CLI, and the GIL released during rollouts."""

import json
import threading
import time

import numpy as np
import pytest

import psps_bench as pb

from test_search import PaperSchedule


@pytest.fixture(scope="module")
def rice():
    return pb.RiceServing()


@pytest.fixture(scope="module")
def two_d():
    return pb.FeedingTwoD()


def test_feeding_2d_task_has_the_scene_demo_and_oracle(two_d, demo_2d_path):
    assert two_d.demo == pb.Trajectory.read(demo_2d_path)
    assert two_d.unit == "px" and two_d.delta0 == 5.0
    assert two_d.candidate(5.0) == pb.smooth(two_d.demo, 5.0).trajectory
    v = two_d.judge(two_d.demo)
    assert v.success, v.reason
    line = pb.smooth(two_d.demo, 1e6).trajectory  # the straight line misses the bowls
    assert not two_d.judge(line).success


def test_a_python_schedule_against_the_task_reproduces_psps_run(psps, two_d, tmp_path):
    out = tmp_path / "run"
    psps("run", "--scene", "feeding-2d", "--out", out)
    summary = json.loads((out / "summary.json").read_text())
    r = pb.search(two_d, schedule=PaperSchedule(two_d.delta0))
    assert r["deltas"] == summary["deltas"]
    assert r["successes"] == summary["successes"]
    assert r["learned_hash"] == summary["learned_hash"]
    assert list(r["bracket"]) == summary["bracket"]
    assert r["teacher"] == "oracle-2d"


def test_rice_task_defaults(rice, demo_rice_path):
    assert rice.demo == pb.Trajectory.read(demo_rice_path)
    assert (rice.threshold, rice.seed, rice.unit, rice.delta0) == (0.5, 0, "rad", 0.1)
    assert "RiceServing" in repr(rice)


def test_rollout_is_deterministic_and_judge_agrees(rice):
    a = rice.rollout(rice.demo)
    b = rice.rollout(rice.demo)
    assert a["valid"] and a["target_mass_g"] > 5.0
    for k in ("target_mass_g", "spoon_mass_g", "source_mass_g", "spilled_mass_g", "lost_particles", "sim_time_s"):
        assert a[k] == b[k], k
    # a lost grain (this rollout loses one) has no position: NaN in both
    assert np.array_equal(a["final_positions"], b["final_positions"], equal_nan=True)
    assert np.isnan(a["final_positions"]).any(axis=1).sum() == a["lost_particles"]
    assert a["final_positions"].dtype == np.float32 and a["final_positions"].shape[1] == 3
    for k, v in a["series"].items():
        assert np.array_equal(v, b["series"][k]), k
    s = a["series"]
    assert len(s["t"]) == len(s["target_g"]) > 10
    assert s["target_g"][-1] == pytest.approx(a["target_mass_g"], abs=1e-9)
    v = rice.judge(rice.demo)
    assert v.success
    assert v.measurements["target_mass_g"] == a["target_mass_g"]
    assert v.measurements["threshold_g"] == 0.5 * a["target_mass_g"]


def test_precheck_matches_the_cli(psps, rice):
    p = psps("precheck", "--delta", "0.1", "--json", check=False)
    cli = json.loads(p.stdout)
    py = rice.precheck(0.1)
    for report in (cli, py):
        report.pop("elapsed_s")  # wall time
    assert py == cli and py["safe"] == (p.returncode == 0)
    again = rice.precheck(rice.candidate(0.1))
    again.pop("elapsed_s")
    assert again == cli


def test_rice_search_reproduces_psps_run(psps, rice, tmp_path):
    out = tmp_path / "run"
    psps("run", "--iterations", "2", "--out", out)
    summary = json.loads((out / "summary.json").read_text())
    r = pb.search(rice, schedule=PaperSchedule(0.1), iterations=2)
    assert r["deltas"] == summary["deltas"] and r["successes"] == summary["successes"]
    assert r["masses"] == summary["masses_g"]
    assert r["learned_hash"] == summary["learned_hash"]


def test_the_gil_is_released_during_a_rollout(rice):
    ticks = []
    stop = threading.Event()

    def watchdog():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.01)

    w = threading.Thread(target=watchdog)
    w.start()
    t0 = time.perf_counter()
    rice.rollout(rice.demo)
    t1 = time.perf_counter()
    stop.set()
    w.join()
    during = [t for t in ticks if t0 < t < t1]
    # a watchdog that needs the GIL every 10 ms kept ticking: at least a third of the ticks it
    # would manage on an idle interpreter (the machine may be loaded), and no gap over 1 s
    assert len(during) >= (t1 - t0) / 0.01 / 3, (len(during), t1 - t0)
    gaps = np.diff([t0, *during, t1])
    assert gaps.max() < 1.0, gaps.max()


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"threshold": 2.0}, "--threshold: expected a fraction in (0, 1], found 2"),
        ({"scene": "feeding-2d"}, "needs a rice-serving scene"),
        ({"scene": "no-such-scene"}, "no-such-scene"),
        ({"smoother": "cubic"}, "--smoother"),
        ({"endpoint_weight": 0.0}, "--endpoint-weight"),
        ({"demo": "no/such/demo.csv"}, "no/such/demo.csv"),
    ],
)
def test_rice_bad_input_is_value_error(kwargs, message):
    with pytest.raises(ValueError) as e:
        pb.RiceServing(**kwargs)
    assert message in str(e.value)


def test_a_rollout_of_the_wrong_channels_is_value_error(rice, two_d):
    with pytest.raises(ValueError):
        rice.rollout(two_d.demo)


def test_a_task_makes_its_own_candidates(two_d):
    with pytest.raises(ValueError, match="give them to the task"):
        pb.search(two_d, smoother="discrete")
