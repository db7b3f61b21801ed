#!/usr/bin/env python3
"""Tracks a top-down video of spheres with trackpy and writes trackpy's table as users do.

    python3 examples/track_video.py FRAMES_DIR OUT.csv [--radius-px R] [--search-px S]

FRAMES_DIR is a PNG sequence with its video.json, as `leidenfrost render SCENE --out DIR`
writes it (a filmed video: export its frames as PNG and write video.json by hand with fps,
width, height). OUT.csv is `trackpy.link`'s DataFrame written with `to_csv` (pandas' index
column included), the input `leidenfrost tracks` and `leidenfrost calibrate-kicks` read.

Needs `pip install trackpy pillow` (not needed by the simulator or its tests).
"""

import argparse
import glob
import json
import os

import numpy as np
import pandas as pd
import trackpy as tp
from PIL import Image


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("frames")
    p.add_argument("out")
    p.add_argument("--radius-px", type=float, help="disc radius [px] (default from video.json)")
    p.add_argument("--search-px", type=float, default=40.0, help="largest move per frame [px]")
    a = p.parse_args()
    info = json.load(open(os.path.join(a.frames, "video.json")))
    files = sorted(glob.glob(os.path.join(a.frames, "frame_*.png")))
    radius = a.radius_px
    if radius is None:
        # The paper's sphere, 1.49 cm across, at the camera's scale.
        radius = 0.5 * 1.49e-2 / info["metres_per_pixel"]
    diameter = 2 * int(radius) + 3  # trackpy wants an odd size a little above the disc's
    tp.quiet()
    # The rendered plate is clean: no bandpass (which biases trackpy's centroid of a flat disc
    # this large by ~4 px here); a filmed video may want trackpy's default preprocessing.
    # One frame at a time: a video does not fit in memory as floats.
    located = []
    for k, f in enumerate(files):
        found = tp.locate(
            np.asarray(Image.open(f)),
            diameter,
            minmass=0.3 * 219 * np.pi * radius**2,
            preprocess=False,
        )
        found["frame"] = k
        located.append(found)
    features = pd.concat(located, ignore_index=True)
    tracks = tp.link(features, search_range=a.search_px, memory=3)
    tracks.to_csv(a.out)
    print(
        f"{len(files)} frames, {len(features)} features, {tracks['particle'].nunique()} "
        f"particles -> {a.out} (fps {info['fps']}, metres per pixel {info['metres_per_pixel']})"
    )


if __name__ == "__main__":
    main()
