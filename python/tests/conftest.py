"""Shared fixtures: the clone's root, its bundled demos, and the `psps` CLI binary to compare with.

The binary is found in this order: $PSPS_BIN, `psps` on PATH, $CARGO_TARGET_DIR/release/psps,
<clone>/target/release/psps. A test that needs it fails (it does not skip) when none exists:
build it with `cargo build --release` (CI's `cargo test --release` builds it).
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def find_psps():
    candidates = [os.environ.get("PSPS_BIN"), shutil.which("psps")]
    if os.environ.get("CARGO_TARGET_DIR"):
        candidates.append(str(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "psps"))
    candidates.append(str(ROOT / "target" / "release" / "psps"))
    for c in candidates:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return c
    return None


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def psps():
    """Runs the CLI: psps(*args) -> CompletedProcess (cwd: the clone, so scenes/ resolve)."""
    exe = find_psps()
    if exe is None:
        pytest.fail(
            "no psps binary: set PSPS_BIN or CARGO_TARGET_DIR, or run `cargo build --release`"
        )

    def run(*args, check=True):
        p = subprocess.run(
            [exe, *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=600
        )
        if check and p.returncode != 0:
            raise AssertionError(f"psps {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def demo_2d_path():
    return ROOT / "assets" / "demos" / "feeding-2d.csv"


@pytest.fixture(scope="session")
def demo_rice_path():
    return ROOT / "assets" / "demos" / "rice-serving.csv"


@pytest.fixture(scope="session")
def small_rice_scene(tmp_path_factory):
    """The bundled rice-serving scene with 600 grains instead of its 658.4 g (1500), its paths made
    absolute: the same rice, a shallower pile, a few times cheaper to roll out."""
    text = (ROOT / "scenes" / "rice-serving.toml").read_text()
    small = text.replace('"../assets/', f'"{ROOT / "assets"}/').replace("fill_mass_g = 658.4", "count = 600")
    assert "count = 600" in small, "the scene's fill mass line moved"
    path = tmp_path_factory.mktemp("scenes") / "rice-small.toml"
    path.write_text(small)
    return path
