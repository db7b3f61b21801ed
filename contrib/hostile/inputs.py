#!/usr/bin/env python3
"""Hostile inputs of issue 19, classes 2, 10 (tracks), 11 and 12, run against a leidenfrost
binary: `contrib/hostile/inputs.py BINARY [--skip-slow] [--dump DIR]`.

Each case runs in its own temporary directory with its input files, under a 4 GiB address-space
limit (so an allocation sized by the input aborts instead of taking the machine's memory), and is
classed as:

- clean refusal: exit 2 and the message names the culprit (the flag, the file's line and column,
  or the scene key) as the case expects;
- correct result: exit 0 where the input is valid, with the output's checks passing (numbers, not
  nulls, where numbers are expected; for class 12 within its time budget);
- silent acceptance: exit 0 where a refusal was expected, or a result with nulls for numbers;
- wrong exit: any other exit code, a refusal that does not name the culprit, or a timeout;
- panic/abort: exit 101, 134 or a signal;
- leftover/clobbered: files left beside the inputs, or an input changed (counted in addition).

stdlib only. Prints one table row per class, and the cases that were not clean with --verbose.
"""

import json
import os
import random
import resource
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
FIG1A = os.path.normpath(os.path.join(HERE, "..", "..", "scenes", "fig1a.toml"))
LIMIT_BYTES = 4 << 30

CLASSES = {
    2: "aborts on allocation",
    10: "accepted though wrong (tracks)",
    11: "messages naming the culprit",
    12: "pair statistics, many spheres",
}


def limit():
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_BYTES, LIMIT_BYTES))
    os.nice(19)


def trackpy(frames=5, particles=2, extra=""):
    s = "frame,particle,x,y\n"
    for f in range(frames):
        for p in range(particles):
            s += f"{f},{p},{10 + 30 * p + f * (p + 1) * 0.7},{20 + 0.5 * f * p}\n"
    return s + extra


def native(extra="", rows=None):
    s = "t,id,x,y,z,vx,vy,vz\n"
    for f in range(6):
        for p in range(3):
            s += f"{f * 0.01},{p},{0.01 * p + 0.001 * f * (p + 1)},{0.002 * f},0,0,0,0\n"
    return s + extra


SCALE = ["--metres-per-pixel", "1e-3", "--fps", "100"]
SPHERE = "[[spheres]]\nposition = [0, 0, 0.03]\n"


class Case:
    def __init__(self, cls, name, args, files=None, refuse=None, avoid=None, ok=None,
                 timeout=60, budget=None):
        self.cls, self.name, self.args = cls, name, args
        self.files = files or {}
        # refuse: substrings the refusal must hold; ok: a check of the JSON (or True).
        self.refuse, self.avoid, self.ok = refuse, avoid or [], ok
        self.timeout, self.budget = timeout, budget


def numbers_where_expected(v):
    """The JSON of `tracks --json`: every dataset's scalar statistics are numbers."""
    for d in v["datasets"]:
        s = d["stats"]
        for k in ["particles", "frames", "rows", "frame_interval", "duration", "contact_rate"]:
            if not isinstance(s.get(k), (int, float)):
                return f"{k} = {s.get(k)}"
        for k in ["mean", "median", "max"]:
            if not isinstance(s["speed"].get(k), (int, float)):
                return f"speed.{k} = {s['speed'].get(k)}"
        # Lags without any pair are null (documented); the first lag has pairs here.
        m = s["msd"]["msd"]
        if not m or not isinstance(m[0], (int, float)):
            return f"msd = {m[:5]}"
    return None


def cases():
    out = []
    add = out.append
    # ---- Class 2: sizes derived from input -------------------------------------------------
    for frame in ["9000000000000000", "1000000000000000", "1000000000000", "1000000000",
                  "10000000", "2000000", "1000001"]:
        add(Case(2, f"tracks frame {frame}", ["tracks", "t.csv", "--json"] + SCALE,
                 {"t.csv": trackpy(3, 2, f"{frame},0,1,2\n")}, refuse=["t.csv line", "column frame"]))
    add(Case(2, "tracks frame 1000000 (at the bound)",
             ["tracks", "t.csv", "--json", "--max-lag", "5"] + SCALE,
             {"t.csv": trackpy(3, 2, "1000000,0,15,20\n1000000,1,40,25\n")}, ok=numbers_where_expected,
             timeout=300))
    for t in ["1e12", "1e9", "1e300"]:
        add(Case(2, f"tracks native t {t}", ["tracks", "n.csv", "--json"],
                 {"n.csv": native(f"{t},0,0,0,0,0,0,0\n")}, refuse=["n.csv", "column t"]))
    add(Case(2, "tracks native median step 1e-300", ["tracks", "n.csv", "--json"],
             {"n.csv": "t,id,x,y\n0,0,0,0\n1e-300,0,1,0\n0,1,1,1\n1e-300,1,2,2\n"},
             refuse=["n.csv", "column t"]))
    for frame in ["9000000000000000", "1000000000000"]:
        add(Case(2, f"calibrate-kicks frame {frame}",
                 ["calibrate-kicks", "--video-tracks", "t.csv"] + SCALE,
                 {"t.csv": trackpy(3, 2, f"{frame},0,1,2\n")}, refuse=["t.csv line", "column frame"]))
    for b in ["1e-12", "1e-10", "1e-9", "7e-7"]:
        add(Case(2, f"tracks --pair-bin {b}", ["tracks", "t.csv", "--json", "--pair-bin", b] + SCALE,
                 {"t.csv": trackpy(20)}, refuse=["--pair-bin"]))
    add(Case(2, "tracks --pair-bin 7.5e-7 (at the bound)",
             ["tracks", "t.csv", "--json", "--pair-bin", "7.5e-7"] + SCALE,
             {"t.csv": trackpy(20)}, ok=numbers_where_expected))
    add(Case(2, "tracks --pair-cutoff 1000 --pair-bin 1e-8",
             ["tracks", "t.csv", "--json", "--pair-cutoff", "1000", "--pair-bin", "1e-8"] + SCALE,
             {"t.csv": trackpy(20)}, refuse=["--pair-bin"]))
    wide = "frame,particle,x,y\n" + "".join(f"0,{p},{p},0\n999999,{p},{p},1\n" for p in range(2000))
    add(Case(2, "tracks 2000 particles spanning 1e6 frames (default lag)",
             ["tracks", "w.csv", "--json"] + SCALE, {"w.csv": wide}, refuse=["--max-lag"], timeout=120))
    for k, h in [("10000", "10000"), ("5000", "5000"), ("2000", "1000"), ("1001", "1000")]:
        add(Case(2, f"calibrate-kappa --kappas {k} --heights {h}",
                 ["calibrate-kappa", "--kappas", k, "--heights", h], refuse=["--kappas"], timeout=120))
    add(Case(2, "calibrate-kappa 1000 x 1000 (estimate)",
             ["calibrate-kappa", "--kappas", "1000", "--heights", "1000"], refuse=["--kappas", "--yes"]))
    # ---- Class 10: accepted though wrong ---------------------------------------------------
    body = "0,0,1,2,5\n1,0,2,2,5\n0,1,5,5,5\n1,1,6,5,5\n2,0,3,2,5\n2,1,7,5,5\n"
    for header in ["frame,particle,x,y,x", "frame,particle,x,y,y", "frame,frame,particle,x,y",
                   "frame,particle,particle,x,y", "frame,particle,x,y,frame",
                   "x,frame,particle,x,y"]:
        add(Case(10, f"tracks header {header}", ["tracks", "h.csv", "--json"] + SCALE,
                 {"h.csv": f"{header}\n{body}"}, refuse=["h.csv line 1 (header)", "column"]))
    nbody = "0,0,0,0,0\n0,1,1,1,0\n0.01,0,0.1,0,0\n0.01,1,1,1,0\n0.02,0,0.2,0,0\n0.02,1,1,1.1,0\n"
    for header in ["t,id,x,y,t", "t,id,id,x,y", "t,id,x,y,x"]:
        add(Case(10, f"tracks native header {header}", ["tracks", "h.csv", "--json"],
                 {"h.csv": f"{header}\n{nbody}"}, refuse=["h.csv line 1 (header)", "column"]))
    add(Case(10, "tracks header frame,particle,x,y,mass (unknown column)",
             ["tracks", "h.csv", "--json"] + SCALE, {"h.csv": f"frame,particle,x,y,mass\n{body}"},
             ok=numbers_where_expected))
    for v, col in [("1e308", "x"), ("-1e308", "x"), ("1e308", "y"), ("1e200", "x"), ("1e7", "y")]:
        row = f"0.06,0,{v},0,0,0,0,0\n" if col == "x" else f"0.06,0,0,{v},0,0,0,0\n"
        add(Case(10, f"tracks native {col} = {v}", ["tracks", "n.csv", "--json"],
                 {"n.csv": native(row)}, refuse=["n.csv line", f"column {col}"]))
    for v in ["1e308", "1e300", "1e10"]:
        add(Case(10, f"tracks trackpy x = {v} px", ["tracks", "t.csv", "--json"] + SCALE,
                 {"t.csv": trackpy(5, 2, f"5,0,{v},2\n")}, refuse=["t.csv line", "column x"]))
    add(Case(10, "tracks native positions of 9e5 m (finite)", ["tracks", "n.csv", "--json"],
             {"n.csv": "t,id,x,y\n0,0,-9e5,0\n0,1,9e5,1\n0.01,0,-8e5,0\n0.01,1,9e5,2\n0.02,0,-7e5,0\n0.02,1,9e5,3\n"},
             ok=numbers_where_expected))
    for lag in ["0"]:
        add(Case(10, f"tracks --max-lag {lag}", ["tracks", "t.csv", "--json", "--max-lag", lag] + SCALE,
                 {"t.csv": trackpy(10)}, refuse=["--max-lag"]))
        add(Case(10, f"calibrate-kicks --max-lag {lag}",
                 ["calibrate-kicks", "--video-tracks", "t.csv", "--max-lag", lag] + SCALE,
                 {"t.csv": trackpy(10)}, refuse=["--max-lag"]))
    add(Case(10, "tracks --max-lag 1", ["tracks", "t.csv", "--json", "--max-lag", "1"] + SCALE,
             {"t.csv": trackpy(10)}, ok=numbers_where_expected))
    add(Case(10, "tracks CRLF, BOM and quoted fields", ["tracks", "q.csv", "--json"] + SCALE,
             {"q.csv": "\ufeff" + "".join(
                 ",".join(f'"{v}"' for v in line.split(",")) + "\r\n"
                 for line in trackpy(6).splitlines())},
             ok=numbers_where_expected))
    # ---- Class 11: messages naming the culprit ---------------------------------------------
    negative = [
        (["render", FIG1A, "--out", "v", "--duration", "-1"], "--duration"),
        (["run", FIG1A, "--duration", "-1", "--no-scene-outputs"], "--duration"),
        (["impact", "--height", "-1"], "--height"),
        (["impact", "--kappa", "-0.5"], "--kappa"),
        (["impact", "--dt", "-1e-6"], "--dt"),
        (["impact", "--n", "-3"], "--n"),
        (["sweep", "--from", "-1e-3"], "--from"),
        (["sweep", "--points", "-3"], "--points"),
        (["calibrate-kappa", "--kappas", "-2"], "--kappas"),
        (["converge", "--ns", "-11,21"], "--ns"),
        (["converge", "--height", "-1"], "--height"),
        (["tracks", "t.csv", "--metres-per-pixel", "1e-3", "--fps", "-100"], "--fps"),
        (["tracks", "t.csv", "--fps", "100", "--metres-per-pixel", "-1e-3"], "--metres-per-pixel"),
        (["tracks", "t.csv", "--diameter", "-0.015"] + SCALE, "--diameter"),
        (["tracks", "t.csv", "--pair-cutoff", "-1"] + SCALE, "--pair-cutoff"),
        (["tracks", "t.csv", "--max-lag", "-1"] + SCALE, "--max-lag"),
        (["calibrate-kicks", "--video-tracks", "t.csv", "--duration", "-1"] + SCALE, "--duration"),
        (["calibrate-kicks", "--video-tracks", "t.csv", "--fraction-range", "-1,2"] + SCALE,
         "--fraction-range"),
        (["render", FIG1A, "--out", "v", "--blur", "-0.5"], "--blur"),
        (["render", FIG1A, "--out", "v", "--jitter-px", "-1"], "--jitter-px"),
    ]
    for args, flag in negative:
        add(Case(11, " ".join(a if a != FIG1A else "fig1a.toml" for a in args), args,
                 {"t.csv": trackpy(5)}, refuse=[flag], avoid=["unexpected argument"]))
    add(Case(11, "tracks --origin-px -1,2 (legal)", ["tracks", "t.csv", "--json", "--origin-px", "-1,2"] + SCALE,
             {"t.csv": trackpy(5)}, ok=numbers_where_expected))
    for ns in ["0", "2", "11,0", "11,200000"]:
        add(Case(11, f"converge --ns {ns}", ["converge", "--ns", ns], refuse=["invalid --ns"],
                 avoid=["--n "]))
    for flag, v in [("--grid", "1"), ("--grid", "1000"), ("--repeats", "1000"), ("--iterations", "100000"),
                    ("--duration", "0.01")]:
        add(Case(11, f"calibrate-kicks {flag} {v}",
                 ["calibrate-kicks", "--video-tracks", "t.csv", flag, v] + SCALE, {"t.csv": trackpy(5)},
                 refuse=[f"invalid {flag}"]))
    add(Case(11, "tracks --pair-cutoff 0.5 --pair-bin 1",
             ["tracks", "t.csv", "--pair-cutoff", "0.5", "--pair-bin", "1"] + SCALE, {"t.csv": trackpy(5)},
             refuse=["invalid --pair-bin"], avoid=["pair bin"]))
    add(Case(11, "tracks --pair-cutoff 0", ["tracks", "t.csv", "--pair-cutoff", "0"] + SCALE,
             {"t.csv": trackpy(5)}, refuse=["invalid --pair-cutoff"], avoid=["pair cutoff"]))
    for flags in [["--pair-cutoff", "0"], ["--fps", "0"], ["--max-lag", "0"]]:
        args = ["tracks", "nope.csv", "--metres-per-pixel", "1e-3"] + flags
        if "--fps" not in flags:
            args += ["--fps", "100"]
        add(Case(11, f"tracks nope.csv {' '.join(flags)} (before reading)", args,
                 refuse=[flags[0]], avoid=["nope.csv"]))
    add(Case(11, "tracks without --metres-per-pixel", ["tracks", "t.csv", "--fps", "100"],
             {"t.csv": trackpy(5)}, refuse=["--metres-per-pixel"]))
    scenes = [
        ("top-level duplicate", f"duration = 1\nduration = 2\n{SPHERE}", "line 2: duration"),
        ("duplicate in [plate]", f"[plate]\nradius = 0.1\nradius = 0.2\n{SPHERE}", "line 3: plate.radius"),
        ("duplicate in [model]", f"[model]\nkappa = 0.5\nalpha = 1e8\nkappa = 0.6\n{SPHERE}",
         "line 4: model.kappa"),
        ("duplicate table", f"[plate]\nradius = 0.1\n[plate]\nhot = true\n{SPHERE}", "line 3: plate"),
        ("duplicate dotted key", f"plate.radius = 0.1\nplate.radius = 0.2\n{SPHERE}", "line 2: plate.radius"),
        ("100001 explicit spheres", "[plate]\nradius = 10\n" + "".join(
            f"[[spheres]]\nposition = [{0.02 * (k % 317) - 3.16:.2f}, {0.02 * (k // 317) - 3.16:.2f}, 0.03]\n"
            for k in range(100_001)), "100001 [[spheres]] entries"),
    ]
    for name, text, want in scenes:
        add(Case(11, f"scene {name}", ["run", "s.toml", "--no-scene-outputs"], {"s.toml": text},
                 refuse=[want], avoid=["spawn.count"]))
    return out


def many_spheres(n, frames, seed, packing):
    """Trackpy rows of n spheres (d = 1.5 cm at 1 mm per pixel) over `frames` frames, uniform in
    a square whose area makes `packing` the area fraction."""
    rng = random.Random(seed)
    side = (n * 15.0 ** 2 / packing) ** 0.5
    lines = ["frame,particle,x,y"]
    pos = [(rng.uniform(0, side), rng.uniform(0, side)) for _ in range(n)]
    for f in range(frames):
        for p, (x, y) in enumerate(pos):
            lines.append(f"{f},{p},{x + rng.uniform(-2, 2):.3f},{y + rng.uniform(-2, 2):.3f}")
    return "\n".join(lines) + "\n"


def slow_cases():
    out = []
    for n, packing, budget in [(20_000, 0.3, 10), (20_000, 3.0, 20), (100_000, 0.3, 30),
                               (500_000, 0.3, 120)]:
        out.append(Case(12, f"tracks {n} spheres x 2 frames, area fraction {packing}",
                        ["tracks", "m.csv", "--json"] + SCALE,
                        {"m.csv": many_spheres(n, 2, n, packing)}, ok=numbers_where_expected,
                        timeout=max(4 * budget, 300), budget=budget))
    return out


def run(binary, case, dump=None):
    d = tempfile.mkdtemp(prefix="lf-hostile-")
    try:
        for name, text in case.files.items():
            with open(os.path.join(d, name), "w", newline="") as f:
                f.write(text)
        before = {n: open(os.path.join(d, n), "rb").read() for n in case.files}
        start = time.time()
        try:
            p = subprocess.run([binary] + case.args, cwd=d, capture_output=True,
                               timeout=case.timeout, preexec_fn=limit)
            code, out, err = p.returncode, p.stdout, p.stderr.decode("utf-8", "replace")
        except subprocess.TimeoutExpired:
            code, out, err = "timeout", b"", "timeout"
        wall = time.time() - start
        left = sorted(set(os.listdir(d)) - set(case.files))
        changed = [n for n in case.files
                   if not os.path.exists(os.path.join(d, n))
                   or open(os.path.join(d, n), "rb").read() != before[n]]
        if dump is not None and code == 0:
            with open(os.path.join(dump, case.name.replace(" ", "_").replace("/", "_") + ".json"),
                      "wb") as f:
                f.write(out)
    finally:
        shutil.rmtree(d, ignore_errors=True)
    if code == "timeout":
        verdict = "wrong exit"
    elif code in (101, 134) or (isinstance(code, int) and code < 0):
        verdict = "panic/abort"
    elif code == 2:
        named = case.refuse is not None and all(s in err for s in case.refuse) \
            and not any(s in err for s in case.avoid) and "panicked" not in err
        verdict = "clean refusal" if named else "wrong exit"
    elif code == 0:
        if case.ok is None:
            verdict = "silent acceptance"
        else:
            problem = None
            if callable(case.ok):
                try:
                    problem = case.ok(json.loads(out))
                except (ValueError, KeyError, TypeError) as e:
                    problem = f"output: {e}"
            if case.budget is not None and wall > case.budget:
                problem = f"{wall:.1f} s, over its budget of {case.budget} s"
            verdict = "correct result" if problem is None else "silent acceptance"
            if problem:
                err = problem
    else:
        verdict = "wrong exit"
    return verdict, code, err.strip().splitlines()[-1:] if err else [], left, changed, wall


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        sys.exit(2)
    binary = os.path.abspath(args[0])
    verbose = "--verbose" in args
    dump = None
    if "--dump" in args:
        dump = args[args.index("--dump") + 1]
        os.makedirs(dump, exist_ok=True)
    todo = cases() + ([] if "--skip-slow" in args else slow_cases())
    cols = ["clean refusal", "correct result", "silent acceptance", "wrong exit", "panic/abort"]
    table = {c: dict.fromkeys(cols + ["cases", "leftover/clobbered"], 0) for c in CLASSES}
    for case in todo:
        verdict, code, last, left, changed, wall = run(binary, case, dump)
        row = table[case.cls]
        row["cases"] += 1
        row[verdict] += 1
        if left or changed:
            row["leftover/clobbered"] += 1
        bad = verdict not in ("clean refusal", "correct result") or left or changed
        if verbose or bad or case.cls == 12:
            extra = f" left {left}" if left else ""
            extra += f" changed {changed}" if changed else ""
            print(f"  [{case.cls}] {case.name}: {verdict} (exit {code}, {wall:.1f} s){extra} "
                  f"{' '.join(last)[:200]}", file=sys.stderr)
    head = ["class", "cases"] + cols + ["leftover/clobbered"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for c, name in CLASSES.items():
        row = table[c]
        if row["cases"]:
            print(f"| {c} {name} | " + " | ".join(str(row[k]) for k in head[1:]) + " |")


if __name__ == "__main__":
    main()
