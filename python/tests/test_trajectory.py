"""Trajectory: numpy round trip, the CLI's CSV and JSON formats, content_hash."""

import json

import numpy as np
import pytest

import psps_bench as pb


def sample():
    t = np.linspace(0.0, 2.0, 7)
    q = np.stack([np.sin(t), t**2 / 3.0, np.cos(3 * t)], axis=1)
    return t, ["a", "b", "c"], q


def test_numpy_round_trip_is_exact():
    t, names, q = sample()
    tr = pb.Trajectory.from_numpy(t, names, q)
    t2, names2, q2 = tr.to_numpy()
    assert names2 == names
    assert t2.dtype == np.float64 and q2.shape == (7, 3)
    assert np.array_equal(t2, t) and np.array_equal(q2, q)
    assert len(tr) == 7 and tr.dim == 3 and tr.duration == 2.0
    # copies, not views of the trajectory
    q2[0, 0] = 99.0
    assert tr.q[0, 0] == q[0, 0]


def test_non_contiguous_and_integer_input():
    t = np.arange(5)  # int
    q = np.asfortranarray(np.arange(10.0).reshape(5, 2))
    tr = pb.Trajectory.from_numpy(t, ["x", "y"], q)
    assert np.array_equal(tr.q, q) and tr.times.dtype == np.float64


def test_csv_round_trip_matches_the_cli_file(demo_2d_path):
    demo = pb.Trajectory.read(demo_2d_path)
    assert demo.to_csv() == demo_2d_path.read_text()
    back = pb.Trajectory.from_csv(demo.to_csv())
    assert back == demo and back.content_hash == demo.content_hash


def test_json_round_trip(tmp_path, demo_rice_path):
    demo = pb.Trajectory.read(demo_rice_path)
    p = tmp_path / "demo.json"
    demo.write(p)
    j = json.loads(p.read_text())
    assert j["names"] == demo.names and len(j["channels"]) == demo.dim
    assert j["channels"][0] == list(demo.q[:, 0]) and j["times"] == list(demo.times)
    assert pb.Trajectory.read(p) == demo
    c = tmp_path / "demo.csv"
    demo.write(c)
    assert c.read_text() == demo_rice_path.read_text()


def test_content_hash_is_fnv1a_of_names_times_values():
    t, names, q = sample()
    tr = pb.Trajectory.from_numpy(t, names, q)
    # independent FNV-1a 64 over names (NUL-terminated), times and channel-major values (LE bits)
    h = 0xCBF29CE484222325
    data = b"".join(n.encode() + b"\0" for n in names)
    data += t.astype("<f8").tobytes() + q.T.astype("<f8").tobytes()
    for b in data:
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    assert tr.content_hash == f"{h:016x}"
    moved = q.copy()
    moved[3, 1] = np.nextafter(moved[3, 1], 1.0)
    assert pb.Trajectory.from_numpy(t, names, moved).content_hash != tr.content_hash


def test_bad_input_raises_value_error_naming_the_problem(tmp_path):
    t, names, q = sample()
    with pytest.raises(ValueError, match="shape"):
        pb.Trajectory.from_numpy(t, names[:2], q)
    bad = q.copy()
    bad[4, 2] = np.nan
    with pytest.raises(ValueError, match="line 6"):
        pb.Trajectory.from_numpy(t, names, bad)
    t2 = t.copy()
    t2[3] = t2[2]
    with pytest.raises(ValueError, match="increas"):
        pb.Trajectory.from_numpy(t2, names, q)
    f = tmp_path / "broken.csv"
    f.write_text("t,a\n0,1\n0.5,x\n1,2\n")
    with pytest.raises(ValueError, match=r"broken\.csv.*line 3"):
        pb.Trajectory.read(f)
    with pytest.raises(ValueError, match="no/such/file.csv"):
        pb.Trajectory.read(tmp_path / "no/such/file.csv")


def test_repr_names_size_and_hash(demo_2d_path):
    demo = pb.Trajectory.read(demo_2d_path)
    r = repr(demo)
    assert "n=544" in r and demo.content_hash in r
