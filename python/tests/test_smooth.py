"""smooth() against `psps smooth`: the same bits, and the same message for bad input."""

import re

import numpy as np
import pytest

import psps_bench as pb


@pytest.mark.parametrize(
    "delta,smoother,weight",
    [(5.0, "spline", 1000.0), (0.5, "discrete", 1000.0), (20.0, "spline", 10.0), (0.0, "spline", 1000.0)],
)
def test_smooth_equals_the_cli_bit_for_bit(psps, tmp_path, demo_2d_path, delta, smoother, weight):
    out = tmp_path / "cand.csv"
    p = psps(
        "smooth", "--demo", demo_2d_path, "--delta", delta, "--smoother", smoother,
        "--endpoint-weight", weight, "--out", out,
    )
    cli = pb.Trajectory.read(out)
    demo = pb.Trajectory.read(demo_2d_path)
    c = pb.smooth(demo, delta, smoother=smoother, endpoint_weight=weight)
    assert c.trajectory.content_hash == cli.content_hash
    assert np.array_equal(c.trajectory.q, cli.q)
    assert c.trajectory.to_csv() == out.read_text()
    # the numbers the CLI prints, to its 7 digits
    m = re.search(r"D = (\S+) \(budget (\S+),.*lambda = (\S+),", p.stdout)
    assert m, p.stdout
    seven = lambda v: float(f"{v:.6e}")  # noqa: E731
    assert [seven(c.distance), seven(c.budget), seven(c.lambda_)] == [float(g) for g in m.groups()]
    m = re.search(r"spline roughness (\S+) -> (\S+), fd roughness (\S+) -> (\S+);", p.stdout)
    assert [seven(v) for v in (c.demo_cost, c.cost, c.demo_fd_cost, c.fd_cost)] == [
        float(g) for g in m.groups()
    ]


def test_the_constraint_is_met_with_equality(demo_rice_path):
    demo = pb.Trajectory.read(demo_rice_path)
    c = pb.smooth(demo, 0.1)
    n = len(demo)
    assert c.budget == pytest.approx(0.1**2 * n, rel=1e-15)
    # D recomputed here from the arrays: endpoints weighted 1000
    w = np.ones(n)
    w[0] = w[-1] = 1000.0
    d = float((w[:, None] * (c.trajectory.q - demo.q) ** 2).sum())
    assert d == pytest.approx(c.budget, rel=1e-9)
    assert c.active and c.budget_miss is None
    assert c.fd_cost < demo.fd_roughness
    assert c.demo_fd_cost == demo.fd_roughness


@pytest.mark.parametrize(
    "kwargs,flag",
    [({"delta": -1.0}, "--delta"), ({"delta": float("nan")}, "--delta"),
     ({"delta": 1.0, "endpoint_weight": 0.0}, "--endpoint-weight")],
)
def test_bad_input_is_value_error_with_the_cli_message(psps, tmp_path, demo_2d_path, kwargs, flag):
    demo = pb.Trajectory.read(demo_2d_path)
    with pytest.raises(ValueError) as e:
        pb.smooth(demo, **kwargs)
    args = ["--delta", kwargs["delta"], "--endpoint-weight", kwargs.get("endpoint_weight", 1000.0)]
    p = psps("smooth", "--demo", demo_2d_path, *args, "--out", tmp_path / "x.csv", check=False)
    assert p.returncode == 2
    assert str(e.value).startswith(flag)
    assert p.stderr.strip() == f"error: {e.value}"


def test_unknown_smoother_is_value_error(demo_2d_path):
    with pytest.raises(ValueError, match="--smoother: expected `spline` or `discrete`, found `cubic`"):
        pb.smooth(pb.Trajectory.read(demo_2d_path), 1.0, smoother="cubic")
