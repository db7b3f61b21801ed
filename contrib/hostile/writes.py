#!/usr/bin/env python3
"""Hostile cases of issue 19, classes 3, 5 and 6, against a leidenfrost binary.

    python3 contrib/hostile/writes.py path/to/leidenfrost [--class 3|5|6]

Class 3: stdout or stderr on /dev/full (text and --json, help and version, errors of every
kind): every write failure must be exit 1 (with a message on stderr when stdout failed),
never a panic (101).
Class 5: SIGINT, SIGTERM and SIGHUP during a response map's build (run, map-error, render,
ensemble): the process must end within 2 s with 128 + the signal, leaving no output, no
temporary and no partial cache file.
Class 6: work that grows with the input (maps of many speeds and masses, long durations,
renders of many frames, calibrations): above an hour it must be refused (exit 2, naming
--yes), above a minute announced on stderr before the work; short work neither.

Each case runs in its own temporary directory (and its own map cache). Prints one table row per
class. Python 3 standard library only.
"""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
FIG1A = os.path.join(ROOT, "scenes", "fig1a.toml")
LIFETIME = os.path.join(ROOT, "scenes", "lifetime.toml")
CROWD = os.path.join(ROOT, "scenes", "crowd.toml")

TRACKS_CSV = (
    "frame,particle,x,y\n0,0,10,10\n1,0,11,10\n2,0,12,11\n3,0,13,11\n4,0,14,12\n5,0,15,12\n"
    "0,1,50,50\n1,1,50,51\n2,1,51,52\n3,1,52,52\n4,1,53,53\n5,1,53,54\n"
)
CONTACTS_CSV = "t_in,t_out\n0,0.01\n0.17,0.18\n0.34,0.35\n0.51,0.52\n"

COLUMNS = [
    "cases",
    "clean refusals",
    "correct results",
    "silent acceptances",
    "wrong exit codes",
    "panics/aborts",
    "late (>2 s after a signal)",
    "leftover/clobbered",
]


class Tally:
    def __init__(self, name):
        self.name = name
        self.counts = {c: 0 for c in COLUMNS}
        self.notes = []

    def add(self, verdict, leftover, note):
        self.counts["cases"] += 1
        self.counts[verdict] += 1
        if leftover:
            self.counts["leftover/clobbered"] += 1
        if verdict not in ("clean refusals", "correct results") or leftover:
            self.notes.append(f"{verdict}{' +leftover' if leftover else ''}: {note}")


def panicked(code, err):
    return code in (101, 134) or (code is not None and code < 0) or "panicked" in err


def workdir():
    d = tempfile.mkdtemp(prefix="lf-hostile-writes-")
    with open(os.path.join(d, "t.csv"), "w") as f:
        f.write(TRACKS_CSV)
    with open(os.path.join(d, "c.csv"), "w") as f:
        f.write(CONTACTS_CSV)
    return d


def listing(d):
    return sorted(os.listdir(d))


def slow_map_scene(d, points, masses, duration=2.0, spheres=1):
    ageing = f"[ageing]\nmass_loss = 1.5e-7\nmap_masses = {masses}\n" if masses > 1 else ""
    body = "".join(
        f"[[spheres]]\nposition = [{0.02 * k - 0.1:.2f}, 0, 0.03]\n" for k in range(spheres)
    )
    with open(os.path.join(d, "scene.toml"), "w") as f:
        f.write(
            f'duration = {duration}\nfidelity = "map"\n[model]\nmap_points = {points}\n'
            f"{ageing}{body}"
        )
    with open(os.path.join(d, "plan.toml"), "w") as f:
        f.write('scene = "scene.toml"\nseed = 1\nreplicates = 2\n')


# ------------------------------------------------------------------------------------ class 3


def class3(binary):
    t = Tally("3 write failures of stdout/stderr")
    tracks = ["tracks", "t.csv", "--metres-per-pixel", "1e-3", "--fps", "100"]
    analyze = ["analyze", "--contacts", "c.csv"]
    out_cases = []
    for args in [
        ["impact"],
        ["impact", "--cold"],
        ["impact", "--height", "0.01"],
        ["sweep", "--points", "3"],
        ["bounce", "--bounces", "3"],
        tracks,
        analyze,
        ["converge", "--ns", "9,17"],
    ]:
        out_cases.append(args)
        out_cases.append(args + ["--json"])
    out_cases += [
        ["--help"],
        ["--version"],
        ["help"],
        ["run", "--help"],
        ["tracks", "--help"],
        ["impact", "-h"],
        ["impact", "--trace", "tr.csv"],
    ]
    err_cases = [
        ["run", "nope.toml"],
        ["run", "nope.toml", "--json"],
        ["impact", "--height", "-1"],
        ["impact", "--dt", "1"],
        ["sweep", "--points", "0"],
        ["run", "--no-such-flag"],
        ["no-such-command"],
        ["impact", "--height"],
        ["tracks", "missing.csv"],
        ["analyze", "--contacts", "missing.csv"],
        ["bounce", "--bounces", "10000000"],
        ["run", "/dev/zero"],
    ]
    full = "/dev/full"
    if not os.path.exists(full):
        print("no /dev/full: class 3 skipped", file=sys.stderr)
        return t
    for args in out_cases:
        d = workdir()
        before = listing(d)
        with open(full, "w") as f:
            p = subprocess.run([binary] + args, cwd=d, stdout=f, stderr=subprocess.PIPE,
                               stdin=subprocess.DEVNULL, timeout=300)
        err = p.stderr.decode(errors="replace")
        code = p.returncode
        extra = [x for x in listing(d) if x not in before and x != "tr.csv"]
        leftover = bool(extra)
        if panicked(code, err):
            v = "panics/aborts"
        elif code == 1 and "stdout" in err:
            v = "correct results"
        elif code == 0:
            v = "silent acceptances"
        else:
            v = "wrong exit codes"
        t.add(v, leftover, f"{' '.join(args)} >/dev/full: exit {code} {err.strip()[:80]!r}")
        shutil.rmtree(d)
    for args in err_cases:
        d = workdir()
        before = listing(d)
        with open(full, "w") as f:
            p = subprocess.run([binary] + args, cwd=d, stdout=subprocess.PIPE, stderr=f,
                               stdin=subprocess.DEVNULL, timeout=300)
        code = p.returncode
        leftover = listing(d) != before
        if code in (101, 134) or code < 0:
            v = "panics/aborts"
        elif code == 1:
            v = "correct results"
        elif code == 0:
            v = "silent acceptances"
        else:
            v = "wrong exit codes"
        t.add(v, leftover, f"{' '.join(args)} 2>/dev/full: exit {code}")
        shutil.rmtree(d)
    # Nothing to say on stderr: success; both streams full: exit 1.
    for args, code_ok in [(["impact", "--json"], 0), (["sweep", "--points", "3"], 0)]:
        d = workdir()
        with open(full, "w") as f:
            p = subprocess.run([binary] + args, cwd=d, stdout=subprocess.PIPE, stderr=f,
                               timeout=300)
        v = "correct results" if p.returncode == code_ok and p.stdout else (
            "panics/aborts" if p.returncode in (101, 134) else "wrong exit codes")
        t.add(v, False, f"{' '.join(args)} 2>/dev/full: exit {p.returncode}")
        with open(full, "w") as f, open(full, "w") as g:
            p = subprocess.run([binary] + args, cwd=d, stdout=f, stderr=g, timeout=300)
        v = "correct results" if p.returncode == 1 else (
            "panics/aborts" if p.returncode in (101, 134) or p.returncode < 0
            else "silent acceptances" if p.returncode == 0 else "wrong exit codes")
        t.add(v, False, f"{' '.join(args)} >/dev/full 2>/dev/full: exit {p.returncode}")
        shutil.rmtree(d)
    return t


# ------------------------------------------------------------------------------------ class 5


def class5(binary):
    t = Tally("5 signals during the map build")
    t.late = 0
    sigs = [("INT", signal.SIGINT), ("TERM", signal.SIGTERM), ("HUP", signal.SIGHUP)]
    commands = [
        ("run", ["run", "scene.toml", "--tracks", "t2.csv", "--plot", "p.png"]),
        ("run-json-rrd", ["run", "scene.toml", "--rrd", "r.rrd", "--json"]),
        ("map-error", ["map-error", "scene.toml", "--out", "e.csv"]),
        ("render", ["render", "scene.toml", "--out", "frames", "--width", "64", "--height", "64",
                    "--truth", "truth.csv"]),
        ("ensemble", ["ensemble", "plan.toml", "--out", "ens"]),
    ]
    scenes = [(10000, 1), (1500, 8)]
    for name, args, points, masses, signame, sig in [
        (n, a, p, m, sn, sg) for n, a in commands for p, m in scenes for sn, sg in sigs
    ]:
        d = workdir()
        slow_map_scene(d, points, masses)
        before = listing(d)
        cache = os.path.join(d, "cache")
        p = subprocess.Popen([binary] + args + ["--cache-dir", cache], cwd=d,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        time.sleep(1.5)
        if p.poll() is not None:
            err = p.stderr.read().decode(errors="replace")
            t.add("wrong exit codes", False,
                  f"{name} {points}x{masses}: ended before the signal ({p.returncode}) {err[:80]!r}")
            shutil.rmtree(d)
            continue
        sent = time.time()
        p.send_signal(sig)
        killed = False
        try:
            code = p.wait(timeout=2.0)
            took = time.time() - sent
        except subprocess.TimeoutExpired:
            try:
                code = p.wait(timeout=8.0)
            except subprocess.TimeoutExpired:
                # Still building 10 s after the signal: killed (its leftovers not judged).
                p.kill()
                code = p.wait()
                killed = True
            took = time.time() - sent
        err = p.stderr.read().decode(errors="replace")
        left = [x for x in listing(d) if x not in before and x != "cache"]
        if name == "ensemble":
            left = [x for x in left if x != "ens"]
            members = os.path.join(d, "ens", "members")
            if os.path.isdir(members):
                left += ["ens/members/" + m for m in os.listdir(members)]
        partial_cache = []
        if os.path.isdir(cache):
            partial_cache = [x for x in os.listdir(cache) if not (x.startswith("map-") and x.endswith(".json"))]
        leftover = bool(left or partial_cache) and not killed
        note = (f"{name} {points}x{masses} SIG{signame}: exit {code} after {took:.1f} s"
                f"{' left ' + str(left + partial_cache) if leftover else ''}")
        if took > 2.0:
            t.late += 1
            v = "late (>2 s after a signal)"
            note += " (the build went on" + (", killed after 10 s)" if killed else ")")
        elif panicked(code, err):
            v = "panics/aborts"
        elif code == 128 + sig:
            v = "correct results"
        else:
            v = "wrong exit codes"
        t.add(v, leftover, note)
        shutil.rmtree(d)
    return t


# ------------------------------------------------------------------------------------ class 6


def watch(binary, args, d, within):
    """Runs `args`; returns (exit code or None if killed, stderr so far, announced?)."""
    p = subprocess.Popen([binary] + args, cwd=d, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    lines = []
    found = threading.Event()

    def read():
        for raw in p.stderr:
            line = raw.decode(errors="replace")
            lines.append(line)
            if "estimated" in line:
                found.set()

    th = threading.Thread(target=read, daemon=True)
    th.start()
    deadline = time.time() + within
    while time.time() < deadline and p.poll() is None and not found.is_set():
        time.sleep(0.05)
    if found.is_set():
        # A refusal says "estimated" too: give the process a moment to exit.
        try:
            p.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            pass
    code = p.poll()
    if code is None:
        p.kill()
        p.wait()
    th.join(timeout=2)
    return code, "".join(lines), found.is_set()


def class6(binary):
    t = Tally("6 work estimates")
    kicks = ["calibrate-kicks", "--video-tracks", "t.csv", "--metres-per-pixel", "1e-3",
             "--fps", "100"]
    # (name, scene maker, args, expected: "refuse" | "announce" | "quiet")
    big = (10000, 64)  # maps of 10 000 speeds at 64 masses: 640 000 chain impacts
    cases = [
        ("run maps 10000x64", big, ["run", "scene.toml"], "refuse"),
        ("map-error maps 10000x64", big, ["map-error", "scene.toml"], "refuse"),
        ("render maps 10000x64", big, ["render", "scene.toml", "--out", "frames"], "refuse"),
        ("ensemble maps 10000x64", big, ["ensemble", "plan.toml", "--out", "ens"], "refuse"),
        ("lifetime 1e5 s", None, ["run", LIFETIME, "--duration", "1e5", "--no-scene-outputs"],
         "refuse"),
        ("crowd 1e5 s", None, ["run", CROWD, "--duration", "1e5", "--no-scene-outputs"],
         "refuse"),
        ("fig1a chain 1e5 s", None, ["run", FIG1A, "--duration", "1e5", "--no-scene-outputs"],
         "refuse"),
        ("one sphere world_step 1e-6, 1e4 s", "one-fine", ["run", "one.toml", "--duration",
                                                          "1e4"], "refuse"),
        ("calibrate-kicks --scene fig1a (chain)", None, kicks + ["--scene", FIG1A], "refuse"),
        ("calibrate-kicks --repeats 100", None, kicks + ["--repeats", "100"], "refuse"),
        ("calibrate-kicks --grid 80", None, kicks + ["--grid", "80"], "refuse"),
        ("calibrate-kicks --duration 3600", None, kicks + ["--duration", "3600"], "refuse"),
        ("render 1 day of frames", None,
         ["render", FIG1A, "--fidelity", "restitution", "--duration", "86400", "--out", "v.mp4"],
         "refuse"),
        ("render 1e5 s at 1000 fps", None,
         ["render", FIG1A, "--fidelity", "restitution", "--duration", "1e5", "--fps", "1000",
          "--out", "frames"], "refuse"),
        ("render lifetime 1e4 s", None, ["render", LIFETIME, "--duration", "1e4", "--out",
                                         "frames"], "refuse"),
        ("converge --ns 100000,100000", None, ["converge", "--ns", "100000,100000"], "refuse"),
        ("sweep --n 40000", None, ["sweep", "--n", "40000"], "refuse"),
        ("bounce --bounces 1e7", None, ["bounce", "--bounces", "10000000"], "refuse"),
    ]
    for points, masses in [(10000, 1), (4000, 4), (2000, 12), (10000, 2)]:
        cases.append((f"run maps {points}x{masses}", (points, masses), ["run", "scene.toml"],
                      "announce"))
    cases += [
        ("one sphere 1e5 s", "one", ["run", "one.toml", "--duration", "1e5"], "announce"),
        ("one sphere map 5e4 s", "one-map", ["run", "one.toml", "--duration", "5e4"], "announce"),
        ("calibrate-kicks bundled", None, kicks, "announce"),
        ("render lifetime 600 s", None, ["render", LIFETIME, "--out", "frames"], "announce"),
        ("map-error maps 4000x4", (4000, 4), ["map-error", "scene.toml"], "announce"),
        ("impact --n 100000", None, ["impact", "--n", "100000"], "announce"),
        ("fig1a chain 1e4 s", None, ["run", FIG1A, "--duration", "1e4", "--no-scene-outputs"],
         "announce"),
        ("sweep --n 5000", None, ["sweep", "--n", "5000"], "announce"),
        ("map-error lifetime", None, ["map-error", LIFETIME], "quiet"),
        ("fig1a 1 s restitution", None,
         ["run", FIG1A, "--duration", "1", "--fidelity", "restitution", "--no-scene-outputs"],
         "quiet"),
        ("impact", None, ["impact"], "quiet"),
        ("sweep 8 points", None, ["sweep", "--points", "8"], "quiet"),
        ("maps 200x1, 1 s", (200, 1), ["run", "scene.toml", "--duration", "1"], "quiet"),
        ("converge default", None, ["converge"], "quiet"),
    ]
    for name, scene, args, expected in cases:
        d = workdir()
        if isinstance(scene, tuple):
            slow_map_scene(d, *scene)
        elif scene in ("one", "one-map", "one-fine"):
            fid = "map" if scene == "one-map" else "restitution"
            step = "world_step = 1e-6\n" if scene == "one-fine" else ""
            with open(os.path.join(d, "one.toml"), "w") as f:
                f.write(f'fidelity = "{fid}"\n{step}[[spheres]]\nposition = [0, 0, 0.03]\n')
        before = listing(d)
        cache = os.path.join(d, "cache")
        full = [binary] + args
        extra = ["--cache-dir", cache] if args[0] in ("run", "map-error", "render", "ensemble",
                                                     "calibrate-kicks") else []
        within = 60.0 if expected == "quiet" else 8.0
        code, err, said = watch(binary, args + extra, d, within)
        refused = code == 2 and "estimated" in err and "--yes" in err
        left = [x for x in listing(d) if x not in before and x != "cache"]
        if expected == "quiet":
            left = []
        if os.path.isdir(cache) and expected == "refuse" and os.listdir(cache):
            left.append("cache/" + ",".join(os.listdir(cache))[:40])
        # Judged only for a process that ended by itself (not one killed here while working).
        leftover = bool(left) and expected == "refuse" and code is not None
        note = f"{name}: exit {code} {'announced' if said else ''} {err.strip().splitlines()[-1][:100] if err.strip() else ''}"
        if panicked(code if code is not None else 0, err):
            v = "panics/aborts"
        elif expected == "refuse":
            if refused:
                v = "clean refusals"
            elif code is None and said:
                v = "wrong exit codes"  # announced but not refused
                note += " (announced, not refused)"
            elif code is None or code == 0:
                v = "silent acceptances"
            else:
                v = "wrong exit codes"
        elif expected == "announce":
            if said and code is None:
                v = "correct results"
            elif code == 2:
                v = "wrong exit codes"  # refused what is under the hour
                note += " (refused below the hour)"
            elif said:
                v = "correct results"
            else:
                v = "silent acceptances"
        else:
            v = "correct results" if code == 0 and not said else "wrong exit codes"
        t.add(v, leftover, note)
        shutil.rmtree(d, ignore_errors=True)
    return t


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    binary = os.path.abspath(sys.argv[1])
    only = sys.argv[3] if len(sys.argv) > 3 and sys.argv[2] == "--class" else None
    tallies = []
    for k, f in (("3", class3), ("5", class5), ("6", class6)):
        if only in (None, k):
            tallies.append(f(binary))
    print(f"binary: {binary}")
    print("| class | " + " | ".join(COLUMNS) + " |")
    print("|---" * (len(COLUMNS) + 1) + "|")
    for t in tallies:
        print(f"| {t.name} | " + " | ".join(str(t.counts[c]) for c in COLUMNS) + " |")
    for t in tallies:
        if getattr(t, "late", 0):
            print(f"class {t.name}: {t.late} cases still running 2 s after the signal")
    for t in tallies:
        for n in t.notes:
            print(f"  [{t.name.split()[0]}] {n}")


if __name__ == "__main__":
    main()
