"""Ctrl-C: a long run in a subprocess sent SIGINT raises KeyboardInterrupt within a second and
leaves no file behind."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import SCENES

CHILD = """
import signal, sys, time
import leidenfrost as lf
# As in a terminal or a notebook, whatever the parent ignored.
signal.signal(signal.SIGINT, signal.default_int_handler)
out = sys.argv[1]
print("running", flush=True)
try:
    lf.run(sys.argv[2], duration=10000.0, rrd=out + "/run.rrd", progress=True)
except KeyboardInterrupt:
    print("KeyboardInterrupt", repr(time.time()), flush=True)
    sys.exit(42)
print("finished", flush=True)
"""


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a subprocess")
def test_ctrl_c_stops_a_run_within_a_second_and_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(out), str(SCENES / "fig1a.toml")],
        # `python -c` puts its working directory first on sys.path: not the source tree's.
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout.readline().strip() == "running"
        # Well into the run: the recording's temporary file is there.
        deadline = time.time() + 60
        while not any(out.iterdir()) and time.time() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)
        assert any(out.iterdir()), "the run did not start writing"
        sent = time.time()
        p.send_signal(signal.SIGINT)
        stdout, stderr = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 42, (stdout, stderr)
    line = stdout.strip().splitlines()[-1].split()
    assert line[0] == "KeyboardInterrupt"
    assert float(line[1]) - sent < 1.0
    assert list(out.iterdir()) == []


def test_ctrl_c_stops_a_sweep_at_once(tmp_path):
    child = """
import signal, sys, time
import leidenfrost as lf
signal.signal(signal.SIGINT, signal.default_int_handler)
print("running", flush=True)
try:
    # Long enough (~1 min on one fast core) that the signal always lands mid-sweep.
    lf.sweep(points=20000, progress=False)
except KeyboardInterrupt:
    print("KeyboardInterrupt", repr(time.time()), flush=True)
    sys.exit(42)
"""
    p = subprocess.Popen(
        [sys.executable, "-c", child], cwd=tmp_path, stdout=subprocess.PIPE, text=True
    )
    try:
        assert p.stdout.readline().strip() == "running"
        time.sleep(1.5)
        sent = time.time()
        p.send_signal(signal.SIGINT)
        stdout, _ = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 42
    assert float(stdout.split()[-1]) - sent < 1.0
