"""Teacher(task, spec): the CLI's simulated teachers (issue 14) from Python, and the built-in
"majority" schedule: the same verdicts as `psps run --teacher SPEC`, deterministic per seed,
composing with trials, bad parameters as ValueError with the CLI's message."""

import json

import numpy as np
import pytest

import psps_bench as pb


@pytest.fixture(scope="module")
def two_d():
    return pb.FeedingTwoD()


def cli_summary(psps, tmp_path, name, *args):
    out = tmp_path / name
    psps("run", "--out", out, *args)
    return json.loads((out / "summary.json").read_text())


def same_run(r, summary):
    assert r["deltas"] == summary["deltas"]
    assert r["successes"] == summary["successes"]
    assert r["learned_hash"] == summary["learned_hash"]
    assert list(r["bracket"]) == summary["bracket"]
    assert r["teacher"] == summary["teacher"]


def test_flip_on_feeding_2d_gives_the_cli_verdicts(psps, two_d, tmp_path):
    cli = cli_summary(
        psps, tmp_path, "flip", "--scene", "feeding-2d", "--teacher", "flip:p=0.3", "--seed", "1",
        "--iterations", "12",
    )
    t = pb.Teacher(two_d, "flip:p=0.3", seed=1)
    assert (t.spec, t.trials, t.seed, t.fit) == ("flip:p=0.3", 1, 1, None)
    r = pb.search(t, iterations=12)
    same_run(r, cli)
    assert r["teacher"] == "flip:p=0.3"
    # flipped against the oracle somewhere, or the test says nothing
    oracle = pb.search(two_d, iterations=12)
    assert r["successes"] != oracle["successes"]


def test_each_teacher_is_deterministic_per_seed(two_d):
    def answers(seed):
        r = pb.search(pb.Teacher(two_d, "flip:p=0.3", seed=seed), iterations=12)
        return r["deltas"], r["successes"]

    assert answers(1) == answers(1)
    assert answers(1) != answers(2)
    # seed defaults to 0 on feeding-2d, as `psps run --seed`
    assert answers(0) == (lambda r: (r["deltas"], r["successes"]))(
        pb.search(pb.Teacher(two_d, "flip:p=0.3"), iterations=12)
    )


def test_the_oracle_teacher_is_the_task(two_d):
    a = pb.search(pb.Teacher(two_d), iterations=4)
    b = pb.search(two_d, iterations=4)
    assert a["deltas"] == b["deltas"] and a["successes"] == b["successes"]
    assert a["teacher"] == b["teacher"] == "oracle-2d"


@pytest.mark.parametrize(
    "scene, spec",
    [
        ("feeding-2d", "flip:p=1.5"),
        ("feeding-2d", "flip:q=0.1"),
        ("feeding-2d", "noisy:sigma=0.1"),
        ("feeding-2d", "myopic"),
        ("feeding-2d", "dice"),
        ("rice-serving", "strict:f=0.4"),
        ("rice-serving", "lenient:f=0.6"),
        ("rice-serving", "noisy:sigma=-1"),
        ("rice-serving", "fitted:no/such/file.jsonl"),
    ],
)
def test_bad_parameters_are_value_errors_with_the_cli_message(psps, scene, spec):
    p = psps("run", "--scene", scene, "--teacher", spec, "--out", "/nonexistent/x", check=False)
    assert p.returncode == 2, p.stderr
    task = pb.FeedingTwoD() if scene == "feeding-2d" else pb.RiceServing()
    with pytest.raises(ValueError) as e:
        pb.Teacher(task, spec)
    assert p.stderr.strip() == f"error: {e.value}"


def test_bad_trials_and_people_are_value_errors(two_d):
    with pytest.raises(ValueError, match="--trials: expected a whole number >= 1, found 0"):
        pb.Teacher(two_d, "flip:p=0.1", trials=0)
    with pytest.raises(ValueError, match="--trials 2: feeding-2d"):
        pb.Teacher(two_d, "flip:p=0.1", trials=2)
    for who in ("human", "replay:x.jsonl"):
        with pytest.raises(ValueError, match="callable teacher"):
            pb.Teacher(two_d, who)
    with pytest.raises(ValueError, match="task: expected RiceServing or FeedingTwoD"):
        pb.Teacher(lambda c, q: True, "flip:p=0.1")


def test_majority_asks_each_delta_until_two_answers_agree(psps, two_d, tmp_path):
    """Against the deterministic oracle, every delta is asked twice and decided as the paper's
    schedule decides it: 6 queries are the paper's first 3 deltas, each twice."""
    paper = cli_summary(psps, tmp_path, "paper", "--scene", "feeding-2d", "--iterations", "3")
    r = pb.search(two_d, schedule="majority", iterations=6)
    assert r["deltas"] == [d for d in paper["deltas"] for _ in (0, 1)]
    assert r["learned_hash"] == paper["learned_hash"] and list(r["bracket"]) == paper["bracket"]
    assert r["schedule"] == "majority(delta0=5,growth=2,split=0.5,votes=3)"
    with pytest.raises(ValueError, match='"majority"'):
        pb.search(two_d, schedule="bisect")


def test_noisy_on_rice_serving_with_trials_gives_the_cli_verdicts(psps, tmp_path, small_rice_scene):
    cli = cli_summary(
        psps, tmp_path, "noisy", "--scene", small_rice_scene, "--teacher", "noisy:sigma=0.1",
        "--trials", "2", "--iterations", "2", "--seed", "3", "--skip-precheck", "--rerun", "off",
    )
    rice = pb.RiceServing(scene=str(small_rice_scene), seed=3)
    t = pb.Teacher(rice, "noisy:sigma=0.1", trials=2)
    assert t.seed == 3, "the task's seed, as psps run --seed"
    r = pb.search(t, iterations=2)
    same_run(r, cli)
    assert r["teacher"] == "noisy:sigma=0.1x2"
    assert r["masses"] == cli["masses_g"]


def test_fitted_from_a_file_with_masses_is_the_maximum_likelihood_curve(root):
    """The bundled example person (masses in the file, so no re-judging): the fit solves the
    likelihood equations of the logistic model, computed here independently."""
    path = root / "scenes" / "sweeps" / "example-person.jsonl"
    t = pb.Teacher(pb.RiceServing(), f"fitted:{path}")
    fit = t.fit
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    x = np.array([r["measurements"]["target_mass_g"] / r["measurements"]["demo_mass_g"] for r in rows])
    y = np.array([1.0 if r["success"] else 0.0 for r in rows])
    assert (fit["n"], fit["successes"]) == (len(rows), int(y.sum()))
    p = 1.0 / (1.0 + np.exp(-fit["slope"] * (x - fit["midpoint"])))
    # d logL / d slope and d logL / d midpoint vanish at the maximum
    assert abs(np.sum((y - p) * (x - fit["midpoint"]))) < 1e-8
    assert abs(np.sum(y - p)) < 1e-8
    lo, hi = fit["midpoint_ci"]
    assert lo < fit["midpoint"] < hi
