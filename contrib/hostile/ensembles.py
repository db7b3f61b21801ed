#!/usr/bin/env python3
"""Hostile cases of `leidenfrost ensemble` and `merge` (issue 19, classes 8, 10 and 11's plan part).

Usage: contrib/hostile/ensembles.py BINARY [CLASS...]

Runs each case in a temporary directory against BINARY and prints, per class, a table row:
cases, clean refusals (exit 2 naming the culprit), correct results, silent acceptances, wrong
exit codes, refusals that do not name the culprit, panics/aborts (exit 101/134/signals, or a
hang), and leftover or clobbered files. A case counts once in the first five outcome columns;
"leftover" is counted besides. `-v` prints every case.

Classes:
  8   two or more processes on the same, overlapping or different shards at once; leftovers of
      killed processes; a process killed while another waits for its member.
  10  plans and members accepted though wrong: a key written twice (both spellings), a member
      file deleted, cut short or changed (counted complete by `ensemble`, refused by `merge`?),
      summary values of the wrong type, files read without a size limit, the interrupted
      `ensemble --json` without "interrupted".
  11  plan errors: each must name the plan's line and the key.
"""

import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
FIG1A = os.path.join(ROOT, "scenes", "fig1a.toml")
VERBOSE = "-v" in sys.argv
ARGS = [a for a in sys.argv[1:] if a != "-v"]
BIN = os.path.abspath(ARGS[0]) if ARGS else None
ONLY = set(ARGS[1:])
TIMEOUT = 60

ENV = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}


def limit_memory():
    # Reading /dev/zero without a limit would take the machine's memory: 3 GB, then an abort.
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def run(args, cwd=None, timeout=TIMEOUT):
    """(exit code or -signal or 'hang', stdout, stderr)."""
    try:
        p = subprocess.run(
            [BIN] + args,
            cwd=cwd,
            env=ENV,
            capture_output=True,
            timeout=timeout,
            preexec_fn=limit_memory,
        )
    except subprocess.TimeoutExpired:
        return "hang", "", ""
    return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")


def spawn(args):
    return subprocess.Popen(
        [BIN] + args,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=limit_memory,
    )


def finish(p, timeout=TIMEOUT):
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        return "hang", "", ""
    return p.returncode, out.decode(errors="replace"), err.decode(errors="replace")


def crashed(code, err=""):
    return code == "hang" or code in (101, 134) or (isinstance(code, int) and code < 0) or "panicked" in err


def as_json(text):
    try:
        return json.loads(text)
    except ValueError:
        return None


def write(path, text):
    with open(path, "w") as f:
        f.write(text)
    return path


def plan(d, body, name="plan.toml"):
    return write(os.path.join(d, name), f'scene = "{FIG1A}"\n{body}')


def quick(d, n, duration=1.0):
    fr = ", ".join(f"{0.1 + 0.05 * i:g}" for i in range(n))
    return plan(
        d,
        f'[set]\nduration = {duration}\nfidelity = "restitution"\n[grid]\n"kicks.fraction" = [{fr}]\n',
        "quick.toml",
    )


def timed(d, members):
    body = ""
    for dur, chain in members:
        fid = "chain" if chain else "restitution"
        body += f'[[members]]\nduration = {dur}\nfidelity = "{fid}"\n'
    return plan(d, body, "timed.toml")


def members_of(out):
    m = os.path.join(out, "members")
    return sorted(os.listdir(m)) if os.path.isdir(m) else []


def numbered(n):
    return [f"{i:05d}" for i in range(n)]


def partial_of(out, i):
    return any(n.startswith(f".{i:05d}.") and n.endswith(".partial") for n in members_of(out))


def wait_until(cond, procs, limit=60):
    t = time.time()
    while not cond():
        if time.time() - t > limit or any(p.poll() is not None for p in procs):
            return False
        time.sleep(0.01)
    return True


# Outcomes of a case: (outcome, leftover) with outcome one of
OUTCOMES = ["refused", "correct", "silent", "wrong_exit", "unnamed", "crash"]


class Case:
    def __init__(self, name, fn):
        self.name, self.fn = name, fn


# ---------------------------------------------------------------- class 8: races


def race_same(n_members, procs, duration, extra=None):
    def case(d):
        p = quick(d, n_members, duration)
        out = os.path.join(d, "out")
        args = ["ensemble", p, "--out", out, "--json", "--threads", "1"]
        ps = [spawn(args + (extra or [])) for _ in range(procs)]
        res = [finish(x) for x in ps]
        return judge_race(res, out, n_members)

    return case


def race_shards(shards, n_members=8, duration=1.0):
    def case(d):
        p = quick(d, n_members, duration)
        out = os.path.join(d, "out")
        ps = []
        for sh in shards:
            args = ["ensemble", p, "--out", out, "--json", "--threads", "1"]
            if sh:
                args += ["--shard", sh]
            ps.append(spawn(args))
        res = [finish(x) for x in ps]
        if all(shards):
            want = sorted({i for sh in shards for i in range(n_members) if i % int(sh.split("/")[1]) == int(sh.split("/")[0])})
        else:
            want = list(range(n_members))
        return judge_race(res, out, n_members, want)

    return case


def judge_race(res, out, n, want=None):
    want = list(range(n)) if want is None else want
    leftover = members_of(out) != [f"{i:05d}" for i in want]
    for code, _, err in res:
        if crashed(code, err):
            return "crash", leftover
    if any(code != 0 for code, _, _ in res):
        return "wrong_exit", leftover
    ran = []
    for _, o, _ in res:
        v = as_json(o)
        if not v:
            return "wrong_exit", leftover
        ran += v.get("ran", [])
    code, _, err = run(["merge", out, "--json"])
    if sorted(ran) != want or code != 0:
        # A member run twice (or not at all) and reported as success.
        return "silent", leftover
    return "correct", leftover


def stale_leftovers(kind):
    """Leftovers of dead processes planted before a run: all must be gone after it."""

    def case(d):
        p = quick(d, 2, 0.5)
        out = os.path.join(d, "out")
        m = os.path.join(out, "members")
        os.makedirs(m)
        me = os.getpid()
        names = {
            "dead-partial": [".00000.999999-0.partial"],
            "reused-pid-partial": [f".00000.{me}-3.partial"],
            "dead-lock": [".00001.lock"],
            "all": [".00000.999999-0.partial", f".00001.{me}-1.partial", ".00000.lock", ".00001.lock"],
        }[kind]
        for n in names:
            if n.endswith(".partial"):
                os.makedirs(os.path.join(m, n))
                write(os.path.join(m, n, "tracks.csv"), "t,id\n1,")
            else:
                write(os.path.join(m, n), "999999")
        code, o, err = run(["ensemble", p, "--out", out, "--json"])
        leftover = members_of(out) != numbered(2)
        if crashed(code, err):
            return "crash", leftover
        if code != 0:
            return "wrong_exit", leftover
        return "correct", leftover

    return case


def killed_then_rerun(d):
    p = timed(d, [(0.3, False), (20.0, True)])
    out = os.path.join(d, "out")
    a = spawn(["ensemble", p, "--out", out, "--threads", "1"])
    if not wait_until(lambda: partial_of(out, 1), [a]):
        a.kill()
        a.wait()
        return "wrong_exit", True
    a.kill()
    a.wait()
    p2 = timed(d, [(0.3, False), (0.3, False)])
    code, o, err = run(["ensemble", p2, "--out", out, "--json"])
    leftover = members_of(out) != numbered(2)
    if crashed(code, err):
        return "crash", leftover
    return ("correct" if code == 0 else "wrong_exit"), leftover


def killed_while_other_waits(d):
    """A holds member 0 (slow) and is killed; B, which left it to A, must complete the plan."""
    p = timed(d, [(20.0, True), (0.3, False)])
    out = os.path.join(d, "out")
    args = ["ensemble", p, "--out", out, "--json", "--threads", "1"]
    a = spawn(args)
    if not wait_until(lambda: partial_of(out, 0), [a]):
        a.kill()
        a.wait()
        return "wrong_exit", True
    b = spawn(args)
    ok = wait_until(lambda: os.path.isdir(os.path.join(out, "members", "00001")), [b], 30)
    a.kill()
    a.wait()
    if not ok:
        code, _, err = finish(b, 5)
        return ("crash" if crashed(code, err) else "wrong_exit"), members_of(out) != numbered(2)
    # B now runs member 0 itself (slow): stop it cleanly once it has, and look at what it says.
    wait_until(lambda: partial_of(out, 0) and not any(f".{a.pid}-" in n for n in members_of(out)), [b], 30)
    time.sleep(0.2)
    b.send_signal(signal.SIGTERM)
    code, o, err = finish(b)
    v = as_json(o) or {}
    leftover = members_of(out) != ["00001"]
    if crashed(code, err):
        return "crash", leftover
    if code == 143 and v.get("interrupted") is True and v.get("ran") == [1]:
        return "correct", leftover
    return "wrong_exit", leftover


def merge_during_run(d):
    p = timed(d, [(0.3, False), (20.0, True)])
    out = os.path.join(d, "out")
    a = spawn(["ensemble", p, "--out", out, "--threads", "1"])
    wait_until(lambda: partial_of(out, 1), [a])
    code, o, err = run(["merge", out, "--json"])
    a.kill()
    a.wait()
    v = as_json(o) or {}
    if crashed(code, err):
        return "crash", False
    if code == 0 and v.get("missing") == [1]:
        return "correct", False
    return "wrong_exit", False


CLASS8 = (
    [Case(f"same shard, 2 processes, 6 members, round {r}", race_same(6, 2, 1.0)) for r in range(4)]
    + [Case(f"same shard, 2 processes, 3 members of 3 s, round {r}", race_same(3, 2, 3.0)) for r in range(3)]
    + [Case(f"same shard, 3 processes, 8 members, round {r}", race_same(8, 3, 1.0)) for r in range(2)]
    + [Case("same shard 0/2 twice at once", race_shards(["0/2", "0/2"]))]
    + [Case("overlapping shards 0/2, 1/2 and all at once", race_shards(["0/2", "1/2", None]))]
    + [Case("overlapping shards 0/3 and all, twice", race_shards(["0/3", None, "0/3", None]))]
    + [Case("different shards 0/3, 1/3, 2/3 at once", race_shards(["0/3", "1/3", "2/3"]))]
    + [Case(f"stale leftovers: {k}", stale_leftovers(k)) for k in ["dead-partial", "reused-pid-partial", "dead-lock", "all"]]
    + [
        Case("a process killed in a member, then a rerun", killed_then_rerun),
        Case("a process killed while another waits for its member", killed_while_other_waits),
        Case("merge while a member runs", merge_during_run),
    ]
)

# ---------------------------------------------------------------- class 10: plans and members

SET = '[set]\nduration = 0.3\nfidelity = "restitution"\n'


def refused_naming(args, *names, cwd=None):
    code, o, err = run(args, cwd=cwd)
    if crashed(code, err):
        return "crash"
    if code == 0:
        return "silent"
    if code != 2:
        return "wrong_exit"
    return "refused" if all(n in err for n in names) else "unnamed"


def dup_case(body, key):
    def case(d):
        p = plan(d, body)
        out = os.path.join(d, "out")
        r = refused_naming(["ensemble", p, "--out", out, "--list"], key)
        if r == "refused":
            # The message must say it is the same key written twice or overlapping.
            _, _, err = run(["ensemble", p, "--out", out, "--list"])
            if "line" not in err:
                r = "unnamed"
        return r, os.path.exists(out)

    return case


DUPS = [
    ("[set] dotted and [set.kicks]", SET + '"kicks.fraction" = 0.1\n[set.kicks]\nfraction = 0.2\n', "kicks.fraction"),
    ("[set] dotted and inline table", SET + '"kicks.fraction" = 0.1\nkicks = { fraction = 0.2 }\n', "kicks.fraction"),
    ("[set] nested dotted three deep", SET + '"plate.radius" = 0.1\n[set.plate]\nradius = 0.12\n', "plate.radius"),
    ("[grid] dotted and [grid.kicks]", SET + '[grid]\n"kicks.fraction" = [0.1]\n[grid.kicks]\nfraction = [0.2, 0.3]\n', "kicks.fraction"),
    ("[set] and [grid] the same key", SET + '"kicks.fraction" = 0.1\n[grid]\n"kicks.fraction" = [0.2, 0.3]\n', "kicks.fraction"),
    ("[set] table and [grid] dotted", SET + '[set.kicks]\nfraction = 0.1\n[grid]\n"kicks.fraction" = [0.2]\n', "kicks.fraction"),
    ("[set] duration and [grid] duration", SET + "[grid]\nduration = [0.2, 0.4]\n", "duration"),
    ("a [[members]] entry, both spellings", SET + '[[members]]\n"kicks.fraction" = 0.1\nkicks = { fraction = 0.3 }\n', "kicks.fraction"),
    ("[set] and a [[members]] entry", SET + '"kicks.fraction" = 0.1\n[[members]]\n"kicks.fraction" = 0.3\n', "kicks.fraction"),
    ("a value and a key inside it", SET + 'kicks = 0.3\n"kicks.fraction" = 0.1\n', "kicks"),
    ("a value in [set], a key inside it in [grid]", SET + 'plate = 1\n[grid]\n"plate.radius" = [0.1]\n', "plate"),
    ("an empty part", SET + '"kicks..fraction" = 0.1\n', "kicks..fraction"),
    ("a trailing dot", SET + '"kicks." = 0.1\n', "kicks."),
]


def member_dir(d, n=2):
    p = quick(d, n, 0.5)
    out = os.path.join(d, "out")
    code, o, err = run(["ensemble", p, "--out", out, "--json"])
    if code != 0:
        raise RuntimeError(f"setup failed: {err}")
    return p, out, os.path.join(out, "members", "00001")


def truncate(f):
    with open(f, "rb") as h:
        b = h.read()
    with open(f, "wb") as h:
        h.write(b[: len(b) // 2])


def member_file_case(file, change, named):
    """The member changed: `ensemble --list` must not count it complete, `ensemble` and `merge`
    must refuse it naming the file (and field)."""

    def case(d):
        p, out, m1 = member_dir(d)
        change(os.path.join(m1, file))
        code, o, err = run(["ensemble", p, "--out", out, "--list", "--json"])
        if crashed(code, err):
            return "crash", False
        v = as_json(o) or {}
        counted = v.get("complete") == 2
        r_ens = refused_naming(["ensemble", p, "--out", out], file, named)
        r_merge = refused_naming(["merge", out], file, named)
        clobbered = os.path.exists(os.path.join(out, "merged.csv"))
        for r in ["crash", "wrong_exit"]:
            if r in (r_ens, r_merge):
                return r, clobbered
        if counted or "silent" in (r_ens, r_merge):
            return "silent", clobbered
        if "unnamed" in (r_ens, r_merge):
            return "unnamed", clobbered
        return "refused", clobbered

    return case


def remove(f):
    os.remove(f)


def edit_summary(key, value):
    def change(f):
        with open(f) as h:
            v = json.load(h)
        if key.startswith("tracks."):
            v["tracks"][key[7:]] = value
        elif value is KeyError:
            del v[key]
        else:
            v[key] = value
        write(f, json.dumps(v))

    return change


def edit_scene(f):
    with open(f) as h:
        t = h.read()
    write(f, t.replace("duration = 0.5", "duration = 0.6"))


def append_junk(f):
    with open(f, "a") as h:
        h.write("9.9,1,2,3\n")


MEMBER_CHANGES = (
    [(f"{f} deleted", f, remove, f) for f in ["summary.json", "tracks.csv", "impacts.csv", "deaths.csv", "scene.toml"]]
    + [(f"{f} cut short", f, truncate, f) for f in ["summary.json", "tracks.csv", "impacts.csv", "scene.toml"]]
    + [("tracks.csv with a row appended", "tracks.csv", append_junk, "tracks.csv")]
    + [("scene.toml changed", "scene.toml", edit_scene, "scene.toml")]
    + [
        (f"summary {k} = {v!r}", "summary.json", edit_summary(k, v), k.split(".")[-1])
        for k, v in [
            ("impacts", "NaN"),
            ("impacts", -1),
            ("spheres", 1.5),
            ("duration", "x"),
            ("mean_bounce_height", -1.0),
            ("steps", None),
            ("tracks.speed_mean", "fast"),
            ("tracks.msd_diffusion", [1]),
            ("tracks", 3),
            ("lost", KeyError),
        ]
    ]
)


def huge_file_case(kind):
    def case(d):
        p, out, m1 = member_dir(d, 1 if kind != "member.json" else 2)
        m0 = os.path.join(out, "members", "00000")
        if kind == "summary.json":
            f = os.path.join(m0, "summary.json")
            os.remove(f)
            os.symlink("/dev/zero", f)
        elif kind == "member.json":
            with open(os.path.join(m0, "member.json"), "a") as h:
                h.write(" " * (17 << 20))
        elif kind == "plan.json":
            with open(os.path.join(out, "plan.json"), "r+b") as h:
                h.truncate(200 << 20)
        r = refused_naming(["merge", out], kind)
        return r, os.path.exists(os.path.join(out, "merged.csv"))

    return case


def interrupted_json(sig, code_wanted):
    def case(d):
        p = timed(d, [(0.3, False), (20.0, True), (0.3, False)])
        out = os.path.join(d, "out")
        a = spawn(["ensemble", p, "--out", out, "--json", "--threads", "1"])
        if not wait_until(lambda: partial_of(out, 1), [a]):
            a.kill()
            a.wait()
            return "wrong_exit", True
        a.send_signal(sig)
        code, o, err = finish(a)
        v = as_json(o)
        leftover = members_of(out) != ["00000"]
        if crashed(code, err) and code != code_wanted:
            return "crash", leftover
        if code != code_wanted or v is None:
            return "wrong_exit", leftover
        return ("correct" if v.get("interrupted") is True else "silent"), leftover

    return case


def manifest_case(kind):
    def case(d):
        p, out, m1 = member_dir(d)
        f = os.path.join(m1, "member.json")
        if kind == "array":
            write(f, "[1, 2]")
        elif kind == "directory":
            os.remove(f)
            os.makedirs(f)
        elif kind == "member id":
            v = json.load(open(f))
            v["member"] = 0
            write(f, json.dumps(v))
        elif kind == "wall NaN":
            t = open(f).read().replace('"wall_seconds": ', '"wall_seconds": "NaN", "x": ')
            write(f, t)
        r = refused_naming(["merge", out], "member.json")
        return r, os.path.exists(os.path.join(out, "merged.csv"))

    return case


CLASS10 = (
    [Case(f"duplicate: {n}", dup_case(b, k)) for n, b, k in DUPS]
    + [Case(f"member: {n}", member_file_case(f, c, k)) for n, f, c, k in MEMBER_CHANGES]
    + [Case(f"size limit: {k}", huge_file_case(k)) for k in ["summary.json", "member.json", "plan.json"]]
    + [Case(f"manifest: {k}", manifest_case(k)) for k in ["array", "directory", "member id", "wall NaN"]]
    + [
        Case("interrupted --json (SIGTERM)", interrupted_json(signal.SIGTERM, 143)),
        Case("interrupted --json (SIGINT)", interrupted_json(signal.SIGINT, 130)),
    ]
)

# ---------------------------------------------------------------- class 11: plan errors' lines


def line_case(body, line, key, whole=False):
    def case(d):
        text = body if whole else f'scene = "{FIG1A}"\n{body}'
        p = write(os.path.join(d, "plan.toml"), text)
        out = os.path.join(d, "out")
        r = refused_naming(["ensemble", p, "--out", out, "--list"], f"line {line}", key)
        return r, os.path.exists(out)

    return case


LINES = [
    ("TOML syntax error", SET + '[grid]\n"kicks.fraction" = = [0.1]\n', 6, "kicks.fraction"),
    ("unterminated string", SET + 'fidelity2 = "chain\n', 5, "fidelity2"),
    ("duplicate TOML key", "seed = 1\nseed = 2\n" + SET, 3, "seed"),
    ("duplicate TOML table", SET + "[grid]\nduration = [1.0]\n[grid]\nseed = [1]\n", 7, "grid"),
    ("unknown top-level key", "replicate = 2\n" + SET, 2, "replicate"),
    ("negative seed", "seed = -1\n" + SET, 2, "seed"),
    ("replicates 0", "replicates = 0\n" + SET, 2, "replicates"),
    ("replicates beyond", "replicates = 10001\n" + SET, 2, "replicates"),
    ("replicates with seed set", "replicates = 2\n" + SET + "seed = 4\n", 2, "replicates"),
    ("set not a table", "set = 3\n", 2, "set"),
    ("grid not a table", "grid = [1]\n", 2, "grid"),
    ("empty grid", SET + "[grid]\n", 5, "grid"),
    ("grid axis not an array", SET + "[grid]\nduration = 0.5\n", 6, "duration"),
    ("grid axis empty", SET + "[grid]\nseed = []\n", 6, "seed"),
    ("grid and members", SET + "[grid]\nseed = [1]\n[[members]]\nseed = 2\n", 7, "members"),
    ("members not tables", "members = [1, 2]\n" + SET, 2, "members"),
    ("members empty", "members = []\n" + SET, 2, "members"),
    ("a plan key inside [set]", SET + "replicates = 2\n", 5, "replicates"),
    ("grid value out of range", SET + '[grid]\n"kicks.fraction" = [0.1, 70.0]\n', 6, "kicks.fraction"),
    ("second member's value out of range", SET + '[[members]]\n"plate.radius" = 0.1\n[[members]]\n"plate.radius" = -1\n', 8, "plate.radius"),
    ("unknown scene key in [set.kicks]", SET + "[set.kicks]\nfractoin = 0.1\n", 6, "kicks.fractoin"),
    ("unknown scene key in grid", SET + '[grid]\n"kicks.fractoin" = [0.1, 0.2]\n', 6, "kicks.fractoin"),
    ("set through a value", SET + '"duration.x" = 1\n', 5, "duration.x"),
    ("wrong type in [set]", SET + 'world_step = "fast"\n', 5, "world_step"),
    ("scene missing", '[set]\nduration = 1.0\n', 1, "scene", True),
    ("scene file absent", 'scene = "nope.toml"\n', 1, "scene", True),
    ("scene not a string", "scene = 3\n", 1, "scene", True),
]

CLASS11 = [Case(f"plan error: {n}", line_case(*rest)) for n, *rest in LINES]

# ---------------------------------------------------------------- the table


def main():
    if not BIN:
        print(__doc__)
        sys.exit(2)
    classes = [("8", "ensemble races", CLASS8), ("10", "plans and members", CLASS10), ("11", "plan errors' lines", CLASS11)]
    rows = []
    for num, title, cases in classes:
        if ONLY and num not in ONLY:
            continue
        counts = {k: 0 for k in OUTCOMES}
        leftovers = 0
        for c in cases:
            d = tempfile.mkdtemp(prefix=f"lf-hostile-ens{num}-")
            try:
                outcome, leftover = c.fn(d)
            except Exception as e:  # a case that could not be set up
                outcome, leftover = "wrong_exit", False
                if VERBOSE:
                    print(f"  setup failed: {e}")
            finally:
                shutil.rmtree(d, ignore_errors=True)
            counts[outcome] += 1
            leftovers += bool(leftover)
            if VERBOSE:
                print(f"  [{num}] {c.name}: {outcome}{' +leftover' if leftover else ''}", flush=True)
        rows.append((num, title, len(cases), counts, leftovers))
    print(f"binary: {BIN}")
    head = "| class | cases | clean refusals | correct results | silent acceptances | wrong exit codes | refusals not naming the culprit | panics/aborts/hangs | leftover or clobbered files |"
    print(head)
    print("|" + "---|" * 9)
    for num, title, n, c, left in rows:
        print(
            f"| {num} {title} | {n} | {c['refused']} | {c['correct']} | {c['silent']} | {c['wrong_exit']} | {c['unnamed']} | {c['crash']} | {left} |"
        )


if __name__ == "__main__":
    main()
