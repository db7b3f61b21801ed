"""Benchmark (not a test): a Python `run` against the same run through the command line, and
the hand-over of a large tracks table.

    python python/benchmarks/run_overhead.py [--repeats 5] [--binary PATH]

1. For scenes/fig1a.toml (20 s, live chains) and scenes/crowd.toml (500 spheres, 5 s, map):
   the wall time of `leidenfrost.run(scene)` (the call, its tables as DataFrames) against the
   command line's process writing the same tables (`run --json --no-scene-outputs --tracks
   --impacts`) and writing none (`run --json --no-scene-outputs`), alternated, medians over the
   repeats; and each run's own `wall_seconds`.
2. A run of 10 million track rows (2000 spheres, 1 ms samples, 5 s, restitution): the time
   from the end of the world's steps to the DataFrame (the call's time less the run's own
   wall time), and the process's peak memory against the table's own bytes.
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

import leidenfrost as lf

ROOT = Path(__file__).resolve().parents[2]


def median(xs):
    return statistics.median(xs)


def overhead(binary, scene_path, duration, repeats):
    scene = lf.Scene.load(scene_path)
    lf.run(scene, duration=duration, progress=False)  # the map's cache, the page cache
    py, cli, bare, py_own, cli_own = [], [], [], [], []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = lf.run(scene, duration=duration, progress=False)
            py.append(time.perf_counter() - t0)
            py_own.append(r.summary["wall_seconds"])
            t0 = time.perf_counter()
            p = subprocess.run(
                [binary, "run", str(scene_path), "--duration", str(duration), "--json",
                 "--no-scene-outputs", "--tracks", f"{d}/t.csv", "--impacts", f"{d}/i.csv"],
                capture_output=True, text=True, check=True,
            )
            cli.append(time.perf_counter() - t0)
            cli_own.append(json.loads(p.stdout)["wall_seconds"])
            t0 = time.perf_counter()
            subprocess.run(
                [binary, "run", str(scene_path), "--duration", str(duration), "--json",
                 "--no-scene-outputs"],
                capture_output=True, text=True, check=True,
            )
            bare.append(time.perf_counter() - t0)
    return {
        "scene": str(scene_path.relative_to(ROOT)),
        "duration": duration,
        "track_rows": len(r.tracks),
        "python_call_s": median(py),
        "cli_process_s": median(cli),
        "overhead": median(py) / median(cli) - 1.0,
        "cli_without_tables_s": median(bare),
        "overhead_over_cli_without_tables": median(py) / median(bare) - 1.0,
        "python_run_wall_s": median(py_own),
        "cli_run_wall_s": median(cli_own),
    }


BIG = """
duration = 5.0
seed = 1
fidelity = "restitution"
[plate]
shape = "flat"
radius = 1.2
rim_height = 0.1
hot = true
[spawn]
count = 2000
region = [-1.1, 1.1, -1.1, 1.1]
drop_height = [0.01, 0.04]
[output]
track_interval = 0.001
"""


def handover():
    scene = lf.Scene.from_toml(BIG, "10-million-row scene")
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    t0 = time.perf_counter()
    r = lf.run(scene, progress=False)
    call = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    table = int(r.tracks.memory_usage(index=False, deep=False).sum())
    return {
        "track_rows": len(r.tracks),
        "table_bytes": table,
        "call_s": call,
        "run_wall_s": r.summary["wall_seconds"],
        "handover_s": call - r.summary["wall_seconds"],
        "peak_rss_growth_bytes": peak - base,
        "peak_over_table": (peak - base) / table,
    }


def main():
    a = argparse.ArgumentParser()
    a.add_argument("--repeats", type=int, default=5)
    a.add_argument("--binary", default=os.environ.get("LEIDENFROST_BIN", str(ROOT / "target/release/leidenfrost")))
    a.add_argument("--only", choices=["overhead", "handover"])
    args = a.parse_args()
    out = {"machine": f"{os.cpu_count()} cores", "python": sys.version.split()[0], "pandas": pd.__version__}
    if args.only != "handover":
        out["fig1a"] = overhead(args.binary, ROOT / "scenes/fig1a.toml", 20.0, args.repeats)
        out["crowd"] = overhead(args.binary, ROOT / "scenes/crowd.toml", 5.0, args.repeats)
    if args.only != "overhead":
        out["handover"] = handover()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
