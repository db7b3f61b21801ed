#!/usr/bin/env python3
"""The serial fraction of a run from a call-graph profile, and Amdahl's bound from it.

    perf record -F 1000 --call-graph dwarf,32768 -o run.data \
        target/release/leidenfrost run SCENE.toml --threads 2 --json
    contrib/measure/serial-fraction.py run.data

A sample is parallel work if its stack is inside one of rayon's parallel iterators, its
`broadcast`, a join or scope, or rapier's staged-solver workers; serial otherwise. Samples whose
leaf is the pool's waiting (sleeping, spinning, yielding) are left out. Prints the counts, the
serial fraction s, 1 / (s + (1 - s) / p) for p = 2 and 16, the serial part by module and its
largest symbols.
"""

import collections
import subprocess
import sys

PARALLEL = (
    "broadcast",
    "rayon::iter::plumbing",
    "bridge_producer_consumer",
    "bridge_unindexed",
    "join_context",
    "in_place_scope",
    "rayon_core::scope",
    "run_worker",
)
IDLE = ("wait_until_cold", "sleep", "futex", "park", "spin", "yield", "schedule", "finish_task_switch", "StageSync")
MODULES = [
    ("rapier's broad phase", ["bvh", "broad_phase", "Bvh"]),
    ("rapier's solver set-up", ["staged_island_solver", "solver"]),
    ("rapier's narrow phase", ["narrow_phase", "pair_"]),
    ("the world", ["leidenfrost"]),
    ("rapier, other", ["rapier3d", "parry3d"]),
    ("kernel, libc, other", [""]),
]


def main():
    script = subprocess.run(
        ["perf", "script", "-i", sys.argv[1], "-F", "tid,ip,sym"], capture_output=True, text=True, check=True
    ).stdout
    counts = collections.Counter()
    serial = collections.Counter()
    for block in script.split("\n\n"):
        frames = [f.strip() for f in block.strip().splitlines()[1:]]
        if not frames:
            continue
        leaf = frames[0].split(" ", 1)[-1]
        if any(k in leaf for k in IDLE):
            counts["idle"] += 1
        elif any(k in " ".join(frames) for k in PARALLEL):
            counts["parallel"] += 1
        else:
            counts["serial"] += 1
            serial[leaf[:100]] += 1
    total = counts["parallel"] + counts["serial"]
    s = counts["serial"] / total
    amdahl = lambda p: 1 / (s + (1 - s) / p)
    print(f"{dict(counts)}: serial fraction {s:.3f}; Amdahl bound {amdahl(2):.2f}x on 2 cores, {amdahl(16):.1f}x on 16")
    by_module = collections.Counter()
    for sym, n in serial.items():
        name = next(m for m, keys in MODULES if any(k in sym for k in keys))
        by_module[name] += n
    for name, n in by_module.most_common():
        print(f"  {n / total:.3f} {name}")
    for sym, n in serial.most_common(10):
        print(f"  {n:6d} {sym}")


if __name__ == "__main__":
    main()
