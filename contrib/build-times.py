#!/usr/bin/env python3
"""Reads cargo's build timings (`cargo build --release --timings` writes
target/cargo-timings/cargo-timing.html) and prints where a cold build spends its time: the
slowest crates, the share of the recording stack (rerun's crates and what only they pull in),
the critical path of the build graph, and an estimate for a machine with more cores.

    python3 contrib/build-times.py TARGET/cargo-timings/cargo-timing.html [--cores 8] [--top 25]

Estimate: with P cores a build takes at least its critical path and at least its compile time
divided by P; the estimate is the larger of the two. Unit times measured on a loaded 2-core machine
include waiting for the other core, so this is an upper estimate for the same per-core speed.
"""
import argparse, collections, json, re

ap = argparse.ArgumentParser()
ap.add_argument("html")
ap.add_argument("--cores", type=int, default=8)
ap.add_argument("--top", type=int, default=25)
a = ap.parse_args()
html = open(a.html, encoding="utf-8").read()
units = json.loads(re.search(r"const UNIT_DATA = (\[.*?\]);", html, re.S).group(1))
total = sum(u["duration"] for u in units)
wall = max(u["start"] + u["duration"] for u in units)
by_crate = collections.Counter()
for u in units:
    by_crate[u["name"]] += u["duration"]

# The recording stack: rerun's own crates (re_*), arrow, and the protocol/TLS/async crates and C
# libraries they bring; a heuristic by name, good enough for the shares below.
RECORDING = re.compile(r"^(re_|arrow|prost|tonic|tokio|h2$|hyper|http|tower|rustls|ring$|aws-lc|"
                       r"zstd|lz4|mcap|moxcms|pxfm|tiff|cros-codecs|jiff|ndarray|fixed$|puffin|"
                       r"opentelemetry|tracing|lexical|flatbuffers|half$|chrono|regex-automata)")
HOT = {"rapier3d", "parry3d", "nalgebra", "simba", "glam", "glamx", "wide", "rayon", "rayon-core",
       "rustfft", "leidenfrost-model", "leidenfrost-world"}
rec = sum(t for n, t in by_crate.items() if RECORDING.match(n))
hot = sum(t for n, t in by_crate.items() if n in HOT)

# Critical path with unlimited cores: a unit starts when the dependency that unblocked it (the
# last to finish in the measured build) has finished, or has emitted its metadata for units
# unblocked by metadata (pipelined builds); the frontend section's end stands for the latter.
index = {u["i"]: u for u in units}
parent = {}
for u in units:
    for j in u.get("unblocked_units", []):
        parent[j] = (u["i"], False)
    for j in u.get("unblocked_rmeta_units", []):
        parent[j] = (u["i"], True)
def metadata_time(u):
    for name, span in u.get("sections") or []:
        if name == "frontend":
            return span["end"]
    return u["duration"]
start = {}
def start_of(i):
    if i not in start:
        start[i] = 0.0
        if i in parent:
            p, by_rmeta = parent[i]
            start[i] = start_of(p) + (metadata_time(index[p]) if by_rmeta else index[p]["duration"])
    return start[i]
end = max(index, key=lambda i: start_of(i) + index[i]["duration"])
critical = start_of(end) + index[end]["duration"]
chain, i = [], end
while i is not None:
    chain.append(index[i]); i = parent.get(i, (None,))[0]
print(f"units: {len(units)}, compile time summed over units: {total:.0f} s, wall: {wall:.0f} s "
      f"(parallelism {total / wall:.2f})")
print(f"recording stack: {rec:.0f} s ({100 * rec / total:.0f} %); hot path (rapier, parry, nalgebra, "
      f"glam, rayon, rustfft, model, world): {hot:.0f} s ({100 * hot / total:.0f} %)")
print(f"critical path: {critical:.0f} s: " + " <- ".join(f"{u['name']} ({u['duration']:.0f} s)" for u in chain[:10]))
est = max(critical, total / a.cores)
print(f"estimate on {a.cores} cores of the same speed: {est:.0f} s ({est / 60:.1f} min)")
print(f"\n{'crate':<28} {'s':>7} {'share':>6}")
for n, t in by_crate.most_common(a.top):
    tag = " recording" if RECORDING.match(n) else (" hot" if n in HOT else "")
    print(f"{n:<28} {t:7.1f} {100 * t / total:5.1f}%{tag}")
