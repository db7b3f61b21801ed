#!/usr/bin/env python3
"""g(r), S(k) and psi_6 of leidenfrost-tracks set beside freud's, on the same frames.

Generates spheres of diameter D in the square [-half, half]^2 at area fraction PHI (a jittered
lattice moved by active Brownian steps, seeded), writes them as a tracks CSV (t, id, x, y in
seconds and metres), runs the crate's `freud_timing` example on it (per-frame times, one thread,
and the rayon throughput) and freud on the same frames, and prints both times and the largest
differences:

- S(k): both sum over the same reciprocal-lattice vectors of the box when the lattice up to k_max
  fits under the crate's MAX_WAVEVECTORS and freud is told to sample all of them
  (num_sampled_k_points); the numbers then agree to round-off. Otherwise each averages a different
  subset and agrees within the bins' sampling error.
- psi_6: six nearest neighbours, non-periodic box: per sphere, to round-off.
- g(r): the crate corrects the edges (trackpy's arcs); freud's RDF is given the spheres whose
  r_max circle lies inside the box as query points (no edge to correct). Two estimators of one
  g(r): they agree within the sampling error of each bin, printed in its units.

Usage: contrib/freud-compare.py [--spheres N] [--frames F] [--phi PHI] [--k-max-diameters K]
       (needs `pip install freud-analysis numpy pandas`; run from the repository root).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd
import freud


def generate(n, frames, d, phi, seed):
    rng = np.random.default_rng(seed)
    side = math.sqrt(n * math.pi * d * d / 4 / phi)
    half = side / 2
    m = math.ceil(math.sqrt(n))
    a = side / m
    ij = np.array([(i, j) for i in range(m) for j in range(m)][:n], dtype=float)
    pos = -half + (ij + 0.5) * a + rng.uniform(-0.25, 0.25, size=(n, 2)) * (a - d)
    theta = rng.uniform(0, 2 * math.pi, n)
    rows = []
    dt, v0 = 0.01, 0.05
    for f in range(frames):
        rows.append(np.column_stack([np.full(n, f * dt), np.arange(n), pos[:, 0], pos[:, 1]]))
        theta += rng.normal(0, 0.3, n)
        pos = pos + v0 * dt * np.column_stack([np.cos(theta), np.sin(theta)])
        pos = np.clip(pos, -half + 1e-9, half - 1e-9)
    return half, np.concatenate(rows)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--spheres", type=int, default=10000)
    p.add_argument("--frames", type=int, default=20)
    p.add_argument("--phi", type=float, default=0.3)
    p.add_argument("--diameter", type=float, default=0.015)
    p.add_argument("--k-max-diameters", type=float, default=4.0,
                   help="k_max in units of 2 pi / diameter")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--example", default=None, help="path of the built freud_timing example")
    a = p.parse_args()
    d = a.diameter
    half, rows = generate(a.spheres, a.frames, d, a.phi, a.seed)
    tmp = tempfile.mkdtemp(prefix="freud-compare-")
    csv = os.path.join(tmp, "tracks.csv")
    pd.DataFrame(rows, columns=["t", "id", "x", "y"]).astype({"id": int}).to_csv(csv, index=False)
    k_max = a.k_max_diameters * 2 * math.pi / d
    example = a.example or os.path.join(
        os.environ.get("CARGO_TARGET_DIR", "target"), "release", "examples", "freud_timing")
    out = subprocess.run([example, csv, repr(half), repr(d), tmp, str(a.frames), repr(k_max)],
                         check=True, capture_output=True, text=True)
    rust = json.loads(out.stdout)

    box = freud.box.Box.square(2 * half)
    box.periodic = [False, False, False]
    frames = [rows[rows[:, 0] == t][:, 2:4] for t in np.unique(rows[:, 0])][: a.frames]
    pts3 = [np.column_stack([f, np.zeros(len(f))]) for f in frames]

    # S(k): the same k-bins (80 from 0 to k_max).
    sk_rust = pd.read_csv(os.path.join(tmp, "sk.csv"))
    lattice = (2 * math.floor(k_max * 2 * half / (2 * math.pi)) + 1) ** 2
    sampled = max(lattice, 10000)
    ssf = freud.diffraction.StaticStructureFactorDirect(
        bins=80, k_max=k_max, k_min=1e-9 * k_max, num_sampled_k_points=sampled)
    pbox = freud.box.Box.square(2 * half)  # S(k) is defined on the box's reciprocal lattice
    t_sk = []
    for i, f in enumerate(pts3):
        t = time.perf_counter()
        ssf.compute((pbox, f), reset=(i == 0))
        t_sk.append(time.perf_counter() - t)
    sk_freud = np.asarray(ssf.S_k)

    # psi_6: six nearest neighbours, non-periodic.
    hexatic = freud.order.Hexatic(k=6)
    psi_rust = pd.read_csv(os.path.join(tmp, "psi6.csv"))
    t_psi, psi_diff = [], 0.0
    for fi, f in enumerate(pts3):
        t = time.perf_counter()
        hexatic.compute((box, f), neighbors={"num_neighbors": 6, "exclude_ii": True})
        t_psi.append(time.perf_counter() - t)
        mine = psi_rust[psi_rust.frame == fi]
        ours = mine.re.values + 1j * mine.im.values
        psi_diff = max(psi_diff, float(np.max(np.abs(ours - hexatic.particle_order))))

    # g(r): interior query points, r_max = 5 d, bins of d / 10.
    r_max = 5 * d
    rdf = freud.density.RDF(bins=50, r_max=r_max)
    t_rdf = []
    for i, f in enumerate(pts3):
        inside = np.all(np.abs(f[:, :2]) <= half - r_max, axis=1)
        t = time.perf_counter()
        rdf.compute((box, f), query_points=f[inside], reset=(i == 0),
                    neighbors={"r_max": r_max, "exclude_ii": True})
        t_rdf.append(time.perf_counter() - t)
    gr_rust = pd.read_csv(os.path.join(tmp, "gr.csv"))
    # freud normalises by the density N / A of the points: the crate by (N - 1) / A.
    n = len(frames[0])
    g_freud = np.asarray(rdf.rdf) * n / (n - 1)
    counts = np.asarray(rdf.bin_counts)
    sigma = np.where(counts > 0, g_freud / np.sqrt(np.maximum(counts, 1)), np.nan)
    z = np.abs(gr_rust.g.values - g_freud) / sigma
    ok = counts > 100

    med = lambda v: float(np.median(v))
    sk_ok = ~np.isnan(sk_rust.s.values) & ~np.isnan(sk_freud)
    print(json.dumps({
        "spheres": rust["spheres"], "frames": rust["frames"], "threads_rust": rust["threads"],
        "k_max": k_max, "k_lattice_full": lattice <= 25000,
        "seconds_per_frame": {
            "rust": rust["seconds_per_frame"],
            "rust_parallel_all_three": rust["parallel_seconds_per_frame_all_three"],
            "freud": {"rdf": med(t_rdf), "sk": med(t_sk), "psi6": med(t_psi)},
        },
        "sk_max_abs_difference": float(np.max(np.abs(sk_rust.s.values[sk_ok] - sk_freud[sk_ok]))),
        "sk_max_relative_difference": float(np.max(np.abs(sk_rust.s.values[sk_ok] / sk_freud[sk_ok] - 1))),
        "psi6_max_abs_difference": psi_diff,
        "gr_max_difference_in_sigma": float(np.nanmax(z[ok])),
        "gr_rms_difference_in_sigma": float(np.sqrt(np.nanmean(z[ok] ** 2))),
    }, indent=1))


if __name__ == "__main__":
    sys.exit(main())
