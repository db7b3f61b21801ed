#!/usr/bin/env python3
"""Hostile cases of issue 19, classes 1, 4, 7 and 9, against a leidenfrost binary.

    python3 contrib/hostile/outputs.py BINARY [--only CLASS]

Class 1: files a command reads (given, or inside a directory it reads) named as outputs.
Class 4: outputs (the recording above all) on a nearly full filesystem (a tmpfs; needs root,
         skipped otherwise).
Class 7: render stopped by a signal.
Class 9: output paths under a file, names of 245-256 bytes, cache directories that are files.

Each case runs in its own temporary directory. Prints one table row per class: cases, clean
refusals (exit 2 naming the culprit), correct results, silent acceptances, wrong exit codes,
panics/aborts (exit 101/134, a signal not sent, or a hang: no exit within the timeout),
leftover or clobbered files.
"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

BIN = None
ONE = 'duration = 0.5\nfidelity = "restitution"\n[[spheres]]\nposition = [0, 0, 0.03]\n[[spheres]]\nposition = [0.03, 0.02, 0.02]\n'
CROWD = 'duration = 1.0\nfidelity = "restitution"\n[spawn]\ncount = 50\nregion = [-0.05, 0.05, -0.05, 0.05]\ndrop_height = [0.01, 0.03]\n'
LONG = 'duration = 60\nfidelity = "restitution"\n[spawn]\ncount = 20\nregion = [-0.05, 0.05, -0.05, 0.05]\ndrop_height = [0.01, 0.03]\n'
SWEEP = ["sweep", "--n", "21", "--points", "2"]
MAP = ('duration = 0.5\nfidelity = "map"\n[model]\nmap_points = 8\n'
       '[[spheres]]\nposition = [0, 0, 0.03]\n[[spheres]]\nposition = [0.03, 0.02, 0.02]\n')


class Tally:
    KEYS = ["cases", "refused", "correct", "silent", "wrong_exit", "panic", "leftover"]

    def __init__(self):
        self.n = {k: 0 for k in self.KEYS}
        self.notes = []

    def add(self, key, note=None):
        self.n[key] += 1
        if note and key not in ("refused", "correct"):
            self.notes.append(note)


def run(args, cwd, env=None, timeout=300):
    e = dict(os.environ)
    if env:
        e.update(env)
    try:
        p = subprocess.run([BIN] + args, cwd=cwd, env=e, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "timeout"
    return p.returncode, p.stderr.decode("utf-8", "replace")


def snapshot(d):
    """Every file under d with its SHA-256 (directories as entries)."""
    out = {}
    for root, dirs, files in os.walk(d):
        for f in files:
            p = os.path.join(root, f)
            try:
                with open(p, "rb") as fh:
                    out[os.path.relpath(p, d)] = hashlib.sha256(fh.read()).hexdigest()
            except OSError:
                out[os.path.relpath(p, d)] = "?"
        for x in dirs:
            out[os.path.relpath(os.path.join(root, x), d) + "/"] = "dir"
    return out


def temporaries(d):
    return [os.path.relpath(os.path.join(r, f), d)
            for r, ds, fs in os.walk(d) for f in fs + ds if ".partial" in f]


def is_panic(code):
    return code is None or code in (101, 134) or code < 0


def judge_refusal(t, name, code, err, culprit, clobbered):
    """A case whose right answer is exit 2 naming `culprit`."""
    t.add("cases")
    if is_panic(code):
        t.add("panic", f"{name}: exit {code}")
    elif code == 2 and culprit in err:
        t.add("refused")
    elif code == 0:
        t.add("silent", f"{name}: exit 0")
    else:
        t.add("wrong_exit", f"{name}: exit {code}: {err.strip().splitlines()[-1:]}")
    if clobbered:
        t.add("leftover", f"{name}: {clobbered}")


def judge_ok(t, name, code, err, good, leftover):
    t.add("cases")
    if is_panic(code):
        t.add("panic", f"{name}: exit {code}")
    elif code == 0 and good:
        t.add("correct")
    elif code == 0:
        t.add("silent", f"{name}: exit 0, wrong result")
    else:
        t.add("wrong_exit", f"{name}: exit {code}: {err.strip().splitlines()[-1:]}")
    if leftover:
        t.add("leftover", f"{name}: {leftover}")


def write(d, name, text):
    p = os.path.join(d, name)
    os.makedirs(os.path.dirname(p), exist_ok=True)
    with open(p, "w") as f:
        f.write(text)
    return p


def fake_ensemble(d, version):
    e = os.path.join(d, "ens")
    write(e, "plan.json",
          '{"axes": [], "members": [{"member": 0, "scene_sha256": "ab"}, '
          '{"member": 1, "scene_sha256": "cd"}]}\n')
    for i, h in [(0, "ab"), (1, "cd")]:
        m = f"members/{i:05d}"
        write(e, f"{m}/member.json", json.dumps({
            "member": i, "point": 0, "replicate": i, "params": {}, "scene_sha256": h,
            "status": "complete", "version": version}))
        write(e, f"{m}/summary.json", '{"spheres": 1, "impacts": 3}\n')
        write(e, f"{m}/tracks.csv", "t,id,x,y,z,vx,vy,vz\n0,0,0,0,0.03,0,0,0\n")
        write(e, f"{m}/impacts.csv", "t,id,v_in,v_out,energy_change,contact_time,mass\n")
        write(e, f"{m}/scene.toml", ONE)
    return e


def version():
    p = subprocess.run([BIN, "--version"], capture_output=True)
    return p.stdout.decode().split()[-1]


# ---------------------------------------------------------------- class 1

def class1():
    t = Tally()
    ver = version()
    base = tempfile.mkdtemp(prefix="lf-c1-")
    try:
        write(base, "one.toml", ONE)
        code, err = run(["run", "one.toml", "--no-scene-outputs", "--tracks", "t.csv",
                         "--impacts", "i.csv"], base)
        assert code == 0, err
        shutil.copy(os.path.join(base, "t.csv"), os.path.join(base, "t2.csv"))
        write(base, "c.csv", "t_in,t_out\n0,0.01\n0.2,0.21\n0.4,0.41\n")
        os.makedirs(os.path.join(base, "parts"))
        # One complete split (a single shard): the reading run would succeed.
        code, err = run(SWEEP + ["--shard", "0/1", "--parts", "parts"], base)
        assert code == 0, err
        os.link(os.path.join(base, "one.toml"), os.path.join(base, "hard.toml"))
        os.symlink("one.toml", os.path.join(base, "sym.toml"))
        os.makedirs(os.path.join(base, "sub"))
        ens_cases = []
        for rel in ["plan.json", "members/00000/summary.json", "members/00000/member.json",
                    "members/00000/tracks.csv", "members/00000/impacts.csv",
                    "members/00000/scene.toml", "members/00001/summary.json",
                    "members/00001/member.json", "members/00001/tracks.csv",
                    "members/00000/../00001/tracks.csv"]:
            ens_cases.append((f"merge --out ens/{rel}", ["merge", "ens", "--out", f"ens/{rel}"],
                              "--out"))
        cases = [
            ("tracks --scene S --plot S",
             ["tracks", "t.csv", "--scene", "one.toml", "--plot", "one.toml"], "--plot"),
            ("tracks --scene S --plot hardlink(S)",
             ["tracks", "t.csv", "--scene", "one.toml", "--plot", "hard.toml"], "--plot"),
            ("tracks --scene S --plot symlink(S)",
             ["tracks", "t.csv", "--scene", "one.toml", "--plot", "sym.toml"], "--plot"),
            ("tracks --scene S --plot sub/../S",
             ["tracks", "t.csv", "--scene", "one.toml", "--plot", "sub/../one.toml"], "--plot"),
            ("tracks --scene symlink(S) --plot S",
             ["tracks", "t.csv", "--scene", "sym.toml", "--plot", "one.toml"], "--plot"),
            ("tracks T --plot T", ["tracks", "t.csv", "--plot", "t.csv"], "--plot"),
            ("tracks T T2 --plot T2", ["tracks", "t.csv", "t2.csv", "--plot", "t2.csv"],
             "--plot"),
            ("tracks T --plot hardlink(T)... via T2 hard", None, None),
            ("run S --tracks S", ["run", "one.toml", "--tracks", "one.toml"], "--tracks"),
            ("run S --plot hardlink(S)", ["run", "one.toml", "--plot", "hard.toml"], "--plot"),
            ("run S --rrd r.rrd --video-tracks V --tracks V",
             ["run", "one.toml", "--rrd", "r.rrd", "--video-tracks", "t.csv", "--tracks",
              "t.csv"], "--tracks"),
            ("render S --truth S", ["render", "one.toml", "--out", "fr", "--truth", "one.toml"],
             "--truth"),
            ("render S --truth hardlink(S)",
             ["render", "one.toml", "--out", "fr", "--truth", "hard.toml"], "--truth"),
            ("map-error S --out S", ["map-error", "one.toml", "--out", "one.toml"], "--out"),
            ("analyze --contacts C --plot C",
             ["analyze", "--contacts", "c.csv", "--plot", "c.csv"], "--plot"),
            ("analyze --contacts C --trajectory C",
             ["analyze", "--contacts", "c.csv", "--trajectory", "c.csv"], "--trajectory"),
            ("sweep --parts P --out P/part", SWEEP + [
                                              "--parts", "parts", "--out",
                                              "parts/sweep.part-0-of-1.json"], "--out"),
            ("sweep --parts P --plot P/part", SWEEP + [
                                               "--parts", "parts", "--plot",
                                               "parts/sweep.part-0-of-1.json"], "--plot"),
            ("sweep --parts P --hertz-plot P/part",
             SWEEP + ["--parts", "parts",
              "--hertz-plot", "parts/sweep.part-0-of-1.json"], "--hertz-plot"),
        ] + ens_cases
        os.link(os.path.join(base, "t.csv"), os.path.join(base, "thard.csv"))
        cases[7] = ("tracks T --plot hardlink(T)", ["tracks", "t.csv", "--plot", "thard.csv"],
                    "--plot")
        for name, args, culprit in cases:
            fake_ensemble(base, ver)
            before = snapshot(base)
            code, err = run(args, base)
            after = snapshot(base)
            changed = [k for k in before if after.get(k) != before[k]]
            junk = temporaries(base)
            judge_refusal(t, name, code, err, culprit, changed + junk)
            # Remove new outputs (not inputs) so cases stay independent.
            for k in after:
                if k not in before and not k.endswith("/"):
                    try:
                        os.remove(os.path.join(base, k))
                    except OSError:
                        pass
            shutil.rmtree(os.path.join(base, "ens"), ignore_errors=True)
            shutil.rmtree(os.path.join(base, "fr"), ignore_errors=True)
        # ensemble: plan inside --out named plan.json; a plan whose scene is DIR/plan.json.
        for name, setup, args in [
            ("ensemble DIR/plan.json --out DIR",
             {"d/base.toml": ONE, "d/plan.json": 'scene = "base.toml"\nreplicates = 1\n'},
             ["ensemble", "d/plan.json", "--out", "d"]),
            ("ensemble P (scene = DIR/plan.json) --out DIR",
             {"d/plan.json": ONE, "d/plan.toml": 'scene = "plan.json"\nreplicates = 1\n'},
             ["ensemble", "d/plan.toml", "--out", "d"]),
            ("ensemble P (scene = ../S) --out dir of S named plan.json",
             {"s/plan.json": ONE, "p/plan.toml": 'scene = "../s/plan.json"\nreplicates = 1\n'},
             ["ensemble", "p/plan.toml", "--out", "s"]),
            ("ensemble symlink DIR/plan.json -> plan --out DIR",
             {"p.toml": 'scene = "one.toml"\nreplicates = 1\n', "e/one.toml": ONE},
             ["ensemble", "e/plan.json", "--out", "e"]),
        ]:
            work = tempfile.mkdtemp(prefix="lf-c1e-")
            write(work, "one.toml", ONE)
            for k, v in setup.items():
                write(work, k, v)
            if "symlink" in name:
                os.symlink(os.path.join(work, "p.toml"), os.path.join(work, "e/plan.json"))
            before = snapshot(work)
            code, err = run(args, work)
            after = snapshot(work)
            changed = [k for k in before if after.get(k) != before[k]]
            judge_refusal(t, name, code, err, "--out", changed + temporaries(work))
            shutil.rmtree(work)
    finally:
        shutil.rmtree(base, ignore_errors=True)
    return t


# ---------------------------------------------------------------- class 9

def class9():
    t = Tally()
    base = tempfile.mkdtemp(prefix="lf-c9-")
    try:
        write(base, "one.toml", ONE)
        write(base, "map.toml", MAP)
        write(base, "file", "x")
        write(base, "c.csv", "t_in,t_out\n0,0.01\n0.2,0.21\n0.4,0.41\n")
        code, err = run(["run", "one.toml", "--no-scene-outputs", "--tracks", "t.csv"], base)
        assert code == 0, err
        write(base, "plan.toml", 'scene = "one.toml"\nreplicates = 1\n')
        under = [
            ("run --tracks file/x", ["run", "one.toml", "--tracks", "file/t.csv"], "--tracks"),
            ("run --impacts file/x", ["run", "one.toml", "--impacts", "file/i.csv"],
             "--impacts"),
            ("run --deaths file/x", ["run", "one.toml", "--deaths", "file/d.csv"], "--deaths"),
            ("run --plot file/x", ["run", "one.toml", "--plot", "file/p.png"], "--plot"),
            ("run --survival-plot file/x",
             ["run", "one.toml", "--survival-plot", "file/s.png"], "--survival-plot"),
            ("run --rrd file/x", ["run", "one.toml", "--rrd", "file/r.rrd"], "--rrd"),
            ("run --rrd file/a/b/x", ["run", "one.toml", "--rrd", "file/a/b/r.rrd"], "--rrd"),
            ("render --out file/frames", ["render", "one.toml", "--out", "file/frames"],
             "--out"),
            ("render --out file/v.mp4", ["render", "one.toml", "--out", "file/v.mp4"], "--out"),
            ("render --truth file/x",
             ["render", "one.toml", "--out", "fr", "--truth", "file/t.csv"], "--truth"),
            ("bounce --out file/x", ["bounce", "--bounces", "3", "--out", "file/b.csv"],
             "--out"),
            ("bounce --audio file/x", ["bounce", "--bounces", "3", "--audio", "file/a.wav"],
             "--audio"),
            ("bounce --plot file/x", ["bounce", "--bounces", "3", "--plot", "file/p.png"],
             "--plot"),
            ("impact --trace file/x", ["impact", "--trace", "file/t.csv"], "--trace"),
            ("impact --plot file/x", ["impact", "--plot", "file/p.png"], "--plot"),
            ("tracks --plot file/x", ["tracks", "t.csv", "--plot", "file/p.png"], "--plot"),
            ("analyze --plot file/x", ["analyze", "--contacts", "c.csv", "--plot", "file/p.png"],
             "--plot"),
            ("map-error --out file/x", ["map-error", "map.toml", "--out", "file/m.csv"],
             "--out"),
            ("merge --out file/x", ["merge", "nodir", "--out", "file/m.csv"], "--out"),
            ("ensemble --out file", ["ensemble", "plan.toml", "--out", "file"], "--out"),
            ("ensemble --out file/sub", ["ensemble", "plan.toml", "--out", "file/sub"],
             "--out"),
        ]
        cache = [
            ("run --cache-dir file", ["run", "map.toml", "--cache-dir", "file"], "--cache-dir"),
            ("run --cache-dir file/sub", ["run", "map.toml", "--cache-dir", "file/sub"],
             "--cache-dir"),
            ("render --cache-dir file",
             ["render", "map.toml", "--out", "fr", "--duration", "0.05", "--cache-dir", "file"],
             "--cache-dir"),
            ("map-error --cache-dir file", ["map-error", "map.toml", "--cache-dir", "file"],
             "--cache-dir"),
            ("ensemble --cache-dir file",
             ["ensemble", "plan.toml", "--out", "e", "--cache-dir", "file"], "--cache-dir"),
        ]
        for name, args, culprit in under + cache:
            before = snapshot(base)
            code, err = run(args, base)
            after = snapshot(base)
            new = [k for k in after if k not in before]
            changed = [k for k in before if after.get(k) != before[k]]
            judge_refusal(t, name, code, err, culprit, changed + new)
            for k in sorted(new):
                p = os.path.join(base, k.rstrip("/"))
                if os.path.isdir(p):
                    shutil.rmtree(p, ignore_errors=True)
                elif os.path.lexists(p):
                    os.remove(p)
        # Long names: legal up to 255 bytes.
        for n in [245, 248, 250, 252, 254, 255]:
            for flag, ext, cmd in [("--tracks", ".csv", ["run", "one.toml"]),
                                   ("--rrd", ".rrd", ["run", "one.toml"]),
                                   ("--plot", ".png", ["run", "one.toml"])]:
                name = "n" * (n - len(ext)) + ext
                before = snapshot(base)
                code, err = run(cmd + ["--no-scene-outputs", flag, name], base)
                after = snapshot(base)
                good = name in after
                extra = [k for k in after if k not in before and k != name]
                judge_ok(t, f"{flag} name of {n} bytes", code, err, good, extra)
                if good:
                    os.remove(os.path.join(base, name))
        for n, args in [(255, ["render", "one.toml", "--duration", "0.05", "--out", "f" * 255]),
                        (255, ["render", "one.toml", "--duration", "0.05", "--out",
                               "v" * 251 + ".mp4"]),
                        (250, ["bounce", "--bounces", "2", "--audio", "a" * 246 + ".wav"]),
                        (253, ["tracks", "t.csv", "--plot", "é" * 124 + "x.png"])]:
            before = snapshot(base)
            code, err = run(args, base)
            after = snapshot(base)
            target = args[-1]
            good = target in after or (target + "/") in after
            extra = [k for k in after if k not in before and not k.startswith(target)]
            judge_ok(t, f"{args[0]} name of {n} bytes", code, err, good, extra)
            p = os.path.join(base, target)
            shutil.rmtree(p, ignore_errors=True) if os.path.isdir(p) else (
                os.path.exists(p) and os.remove(p))
        for n in [256, 300]:
            before = snapshot(base)
            code, err = run(["run", "one.toml", "--tracks", "t" * n], base)
            after = snapshot(base)
            judge_refusal(t, f"--tracks name of {n} bytes", code, err, "--tracks",
                          [k for k in after if k not in before])
    finally:
        shutil.rmtree(base, ignore_errors=True)
    return t


# ---------------------------------------------------------------- class 7

def class7():
    t = Tally()
    for out in ["frames", "v.mp4"]:
        for sig, code_want in [(signal.SIGTERM, 143), (signal.SIGINT, 130), (signal.SIGHUP, 129)]:
            for truth in [False, True]:
                for after_frames in [3, 30]:
                    name = f"render {out} {sig.name} truth={truth} after ~{after_frames} frames"
                    d = tempfile.mkdtemp(prefix="lf-c7-")
                    write(d, "long.toml", LONG)
                    args = ["render", "long.toml", "--out", out, "--pixel-noise", "5"]
                    if truth:
                        args += ["--truth", "truth.csv"]
                    p = subprocess.Popen([BIN] + args, cwd=d, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE)
                    start = time.time()
                    while time.time() - start < 60 and p.poll() is None:
                        grown = False
                        for f in os.listdir(d):
                            if f.startswith("." + out + "."):
                                fp = os.path.join(d, f)
                                if os.path.isdir(fp):
                                    grown = len(os.listdir(fp)) > after_frames
                                else:
                                    grown = os.path.getsize(fp) > after_frames * 50_000
                        if grown:
                            break
                        time.sleep(0.02)
                    p.send_signal(sig)
                    try:
                        p.wait(timeout=60)
                    except subprocess.TimeoutExpired:
                        p.kill()
                        p.wait()
                    code = p.returncode
                    files = sorted(os.listdir(d))
                    t.add("cases")
                    kept = [f for f in files if f != "long.toml"]
                    marked = True
                    if out in kept and out == "frames":
                        try:
                            info = json.load(open(os.path.join(d, out, "video.json")))
                            marked = bool(info.get("interrupted"))
                        except (OSError, ValueError):
                            marked = False
                    elif out in kept:
                        marked = False  # an MP4 says nothing of being cut short
                    if is_panic(code) and code != -sig:
                        t.add("panic", f"{name}: exit {code}")
                    elif code == code_want and (not kept or marked):
                        t.add("correct")
                    elif code == code_want:
                        t.add("silent", f"{name}: kept {kept} unmarked")
                    else:
                        t.add("wrong_exit", f"{name}: exit {code}")
                    if kept and not marked:
                        t.add("leftover", f"{name}: {kept}")
                    shutil.rmtree(d)
    return t


# ---------------------------------------------------------------- class 4 (+ full filesystem)

class Tmpfs:
    def __init__(self, size):
        self.d = tempfile.mkdtemp(prefix="lf-fs-")
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", self.d],
                           capture_output=True)
        if r.returncode != 0:
            os.rmdir(self.d)
            raise OSError(r.stderr.decode())

    def leave_free(self, free):
        st = os.statvfs(self.d)
        fill = max(0, st.f_bavail * st.f_frsize - free)
        with open(os.path.join(self.d, "filler"), "wb") as f:
            f.write(b"\0" * fill)

    def clear(self):
        for f in os.listdir(self.d):
            p = os.path.join(self.d, f)
            shutil.rmtree(p) if os.path.isdir(p) else os.remove(p)

    def close(self):
        subprocess.run(["umount", self.d])
        os.rmdir(self.d)


def class4():
    t = Tally()
    if os.geteuid() != 0:
        print("class 4: skipped (mounting a tmpfs needs root)", file=sys.stderr)
        return t
    inputs = tempfile.mkdtemp(prefix="lf-c4-")
    write(inputs, "crowd.toml", CROWD)
    write(inputs, "one.toml", ONE)
    code, err = run(["run", "crowd.toml", "--rrd", "whole.rrd"], inputs)
    assert code == 0, err
    whole = os.path.getsize(os.path.join(inputs, "whole.rrd"))
    fs = Tmpfs(f"{2 * whole // 1024 + 1024}k")
    try:
        def at(f):
            return os.path.join(fs.d, f)
        kinds = [
            ("CSV", ["run", "crowd.toml", "--tracks", at("t.csv")], "t.csv"),
            ("CSV impacts", ["run", "crowd.toml", "--impacts", at("i.csv")], "i.csv"),
            ("PNG", ["run", "crowd.toml", "--plot", at("p.png")], "p.png"),
            ("WAV", ["bounce", "--audio", at("a.wav")], "a.wav"),
            ("MP4", ["render", "one.toml", "--pixel-noise", "20", "--duration", "0.2", "--out",
                     at("v.mp4")], "v.mp4"),
            ("PNG frames", ["render", "one.toml", "--pixel-noise", "20", "--duration", "0.2",
                            "--out", at("frames")], "frames"),
            ("JSON part", ["sweep", "--n", "21", "--points", "16", "--shard", "0/1",
                           "--parts", fs.d],
             "sweep.part-0-of-1.json"),
            ("RRD", ["run", "crowd.toml", "--rrd", at("r.rrd")], "r.rrd"),
        ]
        for kind, args, target in kinds:
            for free in [0, 4 << 10, 12 << 10]:
                fs.clear()
                fs.leave_free(free)
                judge_full(t, f"{kind}, {free} B free", args, inputs, fs, target)
        # The recording at fractions of its size: cut short anywhere, it is an error.
        for frac in [0.05, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 0.99]:
            fs.clear()
            fs.leave_free(int(whole * frac))
            judge_full(t, f"RRD, {frac:.0%} of it free",
                       ["run", "crowd.toml", "--rrd", at("r.rrd")], inputs, fs, "r.rrd")
        # With room, the recording is whole.
        fs.clear()
        code, err = run(["run", "crowd.toml", "--rrd", at("r.rrd")], inputs)
        judge_ok(t, "RRD with room", code, err,
                 os.path.exists(at("r.rrd")) and os.path.getsize(at("r.rrd")) > 0.9 * whole,
                 temporaries(fs.d))
    finally:
        fs.close()
        shutil.rmtree(inputs)
    return t


def judge_full(t, name, args, cwd, fs, target):
    """Right answer: exit 1 naming target, nothing under a final name, no temporary."""
    code, err = run(args, cwd, timeout=60)
    left = [f for f in os.listdir(fs.d) if f != "filler"]
    t.add("cases")
    if is_panic(code):
        t.add("panic", f"{name}: exit {code} {err if code is None else ''}")
    elif code == 1 and target in err:
        t.add("correct")
    elif code == 0:
        t.add("silent", f"{name}: exit 0 (" + ", ".join(
            f"{f} {os.path.getsize(os.path.join(fs.d, f))} B" for f in left) + ")")
    else:
        t.add("wrong_exit", f"{name}: exit {code}: {err.strip().splitlines()[-1:]}")
    if left:
        t.add("leftover", f"{name}: {left}")


def main():
    global BIN
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    BIN = os.path.abspath(sys.argv[1])
    # A SIGTERM still runs the `finally` blocks (unmounting the tmpfs).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    only = sys.argv[3] if len(sys.argv) > 3 and sys.argv[2] == "--only" else None
    os.environ.setdefault("LEIDENFROST_CACHE", tempfile.mkdtemp(prefix="lf-cache-"))
    rows = []
    for cls, f in [("1 inputs overwritten", class1), ("4 recording/full disk", class4),
                   ("7 render on a signal", class7), ("9 output checks", class9)]:
        if only and not cls.startswith(only):
            continue
        t0 = time.time()
        tally = f()
        rows.append((cls, tally, time.time() - t0))
    head = ["class", "cases", "clean refusals", "correct results", "silent acceptances",
            "wrong exit codes", "panics/aborts", "leftover/clobbered"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for cls, tally, _ in rows:
        n = tally.n
        print(f"| {cls} | {n['cases']} | {n['refused']} | {n['correct']} | {n['silent']} | "
              f"{n['wrong_exit']} | {n['panic']} | {n['leftover']} |")
    for cls, tally, secs in rows:
        print(f"\n{cls} ({secs:.0f} s):", file=sys.stderr)
        for note in tally.notes:
            print("  " + note, file=sys.stderr)


if __name__ == "__main__":
    main()
