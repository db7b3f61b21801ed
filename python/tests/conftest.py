"""Fixtures: the command line's binary, to compare the package's numbers with its --json."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"

# Wall-clock times differ from run to run; everything else must be equal.
WALL = {"wall_seconds", "realtime_factor", "chain_wall_seconds"}


def binary() -> str:
    """The `leidenfrost` binary: $LEIDENFROST_BIN, else the release build of this tree."""
    given = os.environ.get("LEIDENFROST_BIN")
    if given:
        return given
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for p in (target / "release" / "leidenfrost", shutil.which("leidenfrost")):
        if p and Path(p).is_file():
            return str(p)
    pytest.fail(
        "no leidenfrost binary to compare with: build it (cargo build --release) or set "
        "LEIDENFROST_BIN"
    )


def without_wall(value):
    """The JSON value with its wall-clock times left out."""
    if isinstance(value, dict):
        return {k: without_wall(v) for k, v in value.items() if k not in WALL}
    if isinstance(value, list):
        return [without_wall(v) for v in value]
    return value


@pytest.fixture
def cli():
    """Runs the command line with --json; returns its object (or, with check=False, the
    finished process)."""

    def call(*args, cwd=None, check=True):
        p = subprocess.run(
            [binary(), *map(str, args)],
            capture_output=True,
            text=True,
            cwd=cwd,
        )
        if not check:
            return p
        assert p.returncode == 0, p.stderr
        return json.loads(p.stdout)

    return call
