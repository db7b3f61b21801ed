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
    m = math.floor(k_max * 2 * half / (2 * math.pi))
    lattice = (2 * m + 1) * (m + 1)  # the crate's half lattice (its MAX_WAVEVECTORS bound)
    sampled = 2 * lattice if lattice <= 25000 else 10000  # freud's default beyond
    ssf = freud.diffraction.StaticStructureFactorDirect(
        bins=80, k_max=k_max, k_min=1e-9 * k_max, num_sampled_k_points=sampled)
    # freud's direct S(k) takes 3-D boxes only: a slab thinner than 2 pi / k_max has no
    # wavevector out of the plane below k_max, so its lattice is the square's.
    pbox = freud.box.Box(2 * half, 2 * half, 0.9 * 2 * math.pi / k_max)
    t_sk = []
    for i, f in enumerate(pts3):
        t = time.perf_counter()
        ssf.compute((pbox, f), reset=(i == 0))
        t_sk.append(time.perf_counter() - t)
    sk_freud = np.asarray(ssf.S_k)
    # An independent reference on the crate's own lattice (numpy's direct sum, first frame).
    sk_numpy = None
    if lattice <= 25000:
        f = frames[0]
        n_ = np.arange(-m, m + 1) * 2 * math.pi / (2 * half)
        kx, ky = np.meshgrid(n_, n_)
        kx, ky = kx.ravel(), ky.ravel()
        kk = np.hypot(kx, ky)
        sel = (kk > 0) & (kk < k_max)
        rho = np.exp(-1j * (np.outer(kx[sel], f[:, 0]) + np.outer(ky[sel], f[:, 1]))).sum(axis=1)
        s_ = np.abs(rho) ** 2 / len(f)
        b = np.minimum((kk[sel] / (k_max / 80)).astype(int), 79)
        sk_numpy = np.array([s_[b == i].mean() if (b == i).any() else np.nan for i in range(80)])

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
        # The query points are a subset: exclude_ii would compare indices of two lists, so
        # each sphere's pair with itself is left out by a least distance instead.
        rdf.compute((box, f), query_points=f[inside], reset=(i == 0),
                    neighbors={"r_max": r_max, "r_min": 1e-9 * d})
        t_rdf.append(time.perf_counter() - t)
    gr_rust = pd.read_csv(os.path.join(tmp, "gr.csv"))
    # freud normalises by the density N / A of the points: the crate by (N - 1) / A.
    n = len(frames[0])
    g_freud = np.asarray(rdf.rdf) * n / (n - 1)
    counts = np.asarray(rdf.bin_counts)
    sigma = np.where(counts > 0, g_freud / np.sqrt(np.maximum(counts, 1)), np.nan)
    z = np.abs(gr_rust.g.values - g_freud) / sigma
    ok = counts > 100

    if os.environ.get("FREUD_COMPARE_DEBUG"):
        print(np.column_stack([sk_rust.k.values, sk_rust.s.values, np.asarray(ssf.bin_centers), sk_freud]))
        print(np.column_stack([gr_rust.r.values, gr_rust.g.values, np.asarray(rdf.bin_centers), g_freud, counts]))
    med = lambda v: float(np.median(v))
    sk_ok = ~np.isnan(sk_rust.s.values) & ~np.isnan(sk_freud)
    extra = {}
    if sk_numpy is not None:
        # The crate's S(k) of the first frame alone, for the numpy reference.
        first = subprocess.run([example, csv, repr(half), repr(d), tmp + "/first", "1", repr(k_max)],
                               check=True, capture_output=True, text=True)
        sk1 = pd.read_csv(os.path.join(tmp, "first", "sk.csv")).s.values
        ok1 = ~np.isnan(sk1) & ~np.isnan(sk_numpy)
        extra["sk_first_frame_max_relative_difference_to_numpy_direct_sum"] = float(
            np.max(np.abs(sk1[ok1] / sk_numpy[ok1] - 1)))
    print(json.dumps({**extra,
        "spheres": rust["spheres"], "frames": rust["frames"], "threads_rust": rust["threads"],
        "k_max": k_max, "k_lattice_full": lattice <= 25000, "k_vectors_half_lattice": lattice,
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
