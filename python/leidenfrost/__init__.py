"""leidenfrost: the elastic Leidenfrost effect from Python.

Hydrogel spheres bouncing on a hot plate (Waitukaitis et al., Nature Physics 13, 1095
(2017)): the paper's chain model of one impact, bounce sequences, the many-sphere world and
the statistics of tracks, filmed or simulated. SI units everywhere (seconds, metres, kg,
pixels only where a camera is named).

The numbers are the command line's: each function returns what ``leidenfrost <command>
--json`` prints for the same input (the same library underneath, no subprocess).

    >>> import leidenfrost as lf
    >>> lf.impact(height=0.035)["rebound_height"]          # one hot impact (Fig. 4c)
    >>> lf.sweep(points=12)                                 # Fig. 4d's curves, a DataFrame
    >>> scene = lf.Scene.load("scenes/fig1a.toml").set("kicks.fraction", 0.3)
    >>> r = lf.run(scene, duration=2.0)                     # r.tracks: trackpy's columns
    >>> lf.track_stats(r.tracks)["msd"]                     # the tool's MSD, VACF, g(r), ...

Long calls release the GIL, show a tqdm bar when tqdm is installed (``progress=False`` for
none) and stop on Ctrl-C or a notebook's interrupt within a second, raising
``KeyboardInterrupt`` with no file left behind. Bad input raises :class:`SceneError` (a
``ValueError``) with the command line's message.
"""

from __future__ import annotations

import io
import json
import os
import warnings
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np
import pandas as pd

from . import _native
from ._errors import SceneError
from ._progress import bars, close

__version__: str = _native.__version__

__all__ = [
    "SceneError",
    "Scene",
    "Run",
    "impact",
    "sweep",
    "bounce",
    "run",
    "track_stats",
    "msd",
    "render",
    "calibrate_kicks",
    "model_keys",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]


def model_keys() -> List[str]:
    """The chain model's keywords, taken by :func:`impact`, :func:`sweep` and :func:`bounce`:
    the command line's model and numerics flags without ``--`` (``n``, ``kappa``, ``alpha``,
    ``tau``, ``trap_height``, ``ks_factor``, ``beta_s``, ``contact_area``, ``gravity``,
    ``diameter``, ``mass``, ``youngs_modulus``, ``stepper``, ``policy``, ``dt``,
    ``accuracy``)."""
    return list(_native.model_keys())


def _call(fn, *args, progress: bool):
    cb = bars(progress)
    try:
        return fn(*args, cb)
    finally:
        close(cb)


def impact(
    height: float = 0.035,
    hot: bool = True,
    *,
    n_auto: bool = False,
    trace: bool = False,
    trace_interval: float = 2e-6,
    progress: bool = True,
    **model: Any,
) -> Dict[str, Any]:
    """One impact of the chain model (Fig. 4c), as ``leidenfrost impact --json``.

    Parameters
    ----------
    height : drop height H [m], in [0, 100]; the chain touches the plate at sqrt(2 g H).
    hot : hot plate (215 C, the vapour law on) or cold (25 C).
    n_auto : run with the smallest N whose rebounds over Fig. 4d's range stay within the
        accuracy target of those at ``n`` (the result's ``n_choice`` says how it chose).
    trace : add ``result["trace"]``, a DataFrame (t [s] since first touch, gap [m],
        pressure [Pa], area [m^2], centre_height [m], centre_velocity [m/s],
        plate_force [N]) sampled every ``trace_interval`` [s].
    **model : the chain's parameters (:func:`model_keys`), defaults the paper's.

    Returns
    -------
    dict : rebound_height [m], energy_change [J], contact_time [s], impulse [N s],
        mean_force and peak_force [N], max_gap [m], gap_cycles, gap_frequency [Hz], ...
    """
    text, columns = _call(
        _native.impact,
        json.dumps(model),
        float(height),
        bool(hot),
        bool(n_auto),
        float(trace_interval) if trace else None,
        progress=progress,
    )
    result = json.loads(text)
    if columns is not None:
        result["trace"] = pd.DataFrame(columns, copy=False)
    return result


def sweep(
    from_height: float = 0.002,
    to_height: float = 0.1,
    points: int = 40,
    *,
    n_auto: bool = False,
    progress: bool = True,
    full: bool = False,
    **model: Any,
):
    """Cold and hot impacts over log-spaced drop heights (Fig. 4d), as ``leidenfrost sweep``:
    by default 40 heights from 2 mm to 10 cm.

    Returns a DataFrame, one row per drop height: drop_height, rebound_cold, rebound_hot [m],
    energy_loss, energy_injection [J], peak forces [N], contact times [s] and Hertz's. Its
    ``attrs`` hold ``equilibrium_height`` [m] (None if out of range), ``crossings`` and ``n``.
    With ``full=True``, the command line's whole JSON object instead (a dict).
    """
    text = _call(
        _native.sweep,
        json.dumps(model),
        float(from_height),
        float(to_height),
        int(points),
        bool(n_auto),
        progress=progress,
    )
    value = json.loads(text)
    if full:
        return value
    df = pd.DataFrame(value["points"])
    for k in ("equilibrium_height", "crossings", "n", "n_choice"):
        df.attrs[k] = value[k]
    return df


def bounce(
    height: Optional[float] = None,
    hot: Optional[bool] = None,
    *,
    experiment: Optional[str] = None,
    bounces: Optional[int] = None,
    duration: Optional[float] = None,
    rest_height: Optional[float] = None,
    fluctuations: bool = False,
    trap_height_spread: Optional[float] = None,
    alpha_spread: Optional[float] = None,
    seed: Optional[int] = None,
    mass_loss: Union[None, bool, float] = None,
    progress: bool = True,
    full: bool = False,
    **model: Any,
):
    """One sphere's bounce sequence (Fig. 1d-f, 2a-b), as ``leidenfrost bounce --json``.

    ``experiment`` is one of the paper's (``fig1d``, ``fig1e``, ``fig1f``); otherwise a drop
    from ``height`` [m] (default 0.06) on a hot (default) or cold plate, for ``bounces``
    impacts (default 40) or ``duration`` [s]. ``mass_loss=True`` boils off the paper's
    1.5e-7 kg per hot impact (or give kg).

    Returns a DataFrame, one row per bounce (index, t_in, t_out [s], drop_height,
    rebound_height [m], impact_speed, release_speed [m/s], energy_change,
    energy_injection [J], contact_time [s], mass [kg], ...); its ``attrs`` hold the
    sequence's summary (steady_height, came_to_rest, energy means). ``full=True``: the JSON.
    """
    options = {
        "experiment": experiment,
        "height": height,
        "hot": hot,
        "bounces": bounces,
        "duration": duration,
        "rest_height": rest_height,
        "fluctuations": fluctuations,
        "trap_height_spread": trap_height_spread,
        "alpha_spread": alpha_spread,
        "seed": seed,
        "mass_loss": mass_loss,
    }
    text = _call(
        _native.bounce,
        json.dumps(model),
        json.dumps(options),
        progress=progress,
    )
    value = json.loads(text)
    if full:
        return value
    df = pd.DataFrame(value["bounces"])
    for k, v in value.items():
        if k != "bounces":
            df.attrs[k] = v
    return df


class Scene:
    """A scene of the many-sphere world (scenes/README.md documents its keys).

    Read one with :meth:`load` (a TOML file) or :meth:`from_toml` (a string); change any key
    by its dotted name, the names of an ensemble plan's ``[set]``::

        scene = Scene.load("scenes/fig1a.toml")
        scene.set("kicks.fraction", 0.3).set("duration", 2.0)

    Every change is checked with the whole scene as a scene file is: a bad key or value
    raises :class:`SceneError` naming it (a key of the file by its line) and the accepted
    range, and leaves the scene as it was.
    """

    def __init__(self, native: "_native.Scene") -> None:
        self._native = native

    @classmethod
    def load(cls, path: PathLike) -> "Scene":
        """Reads and checks the scene file at ``path``."""
        return cls(_native.Scene.from_file(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, source: str = "<string>") -> "Scene":
        """Parses and checks a scene from TOML ``text``; messages start with ``source``."""
        return cls(_native.Scene.from_toml(text, source))

    def set(self, key: str, value: Any) -> "Scene":
        """Sets the dotted ``key`` (``"kicks.fraction"``, ``"spawn.count"``) to ``value`` (a
        number, bool, string, list or dict); returns the scene, so calls chain."""
        if isinstance(value, np.generic):
            value = value.item()
        self._native.set(key, json.dumps(value))
        return self

    def get(self, key: str) -> Any:
        """The value at the dotted ``key``, defaults included; KeyError if no such key."""
        text = self._native.get(key)
        if text is None:
            raise KeyError(key)
        return json.loads(text)

    def copy(self) -> "Scene":
        """An independent copy (changes to one leave the other)."""
        return Scene(self._native.copy())

    def to_toml(self) -> str:
        """The scene as TOML: the text read, with the keys set since."""
        return self._native.to_toml()

    def to_dict(self) -> Dict[str, Any]:
        """The whole scene, defaults included."""
        return json.loads(self._native.to_json())

    @property
    def source(self) -> str:
        """Where it was read from (a path, or ``<string>``)."""
        return self._native.source

    @property
    def changed(self) -> List[str]:
        """The keys set since it was read, in order."""
        return list(self._native.changed)

    @property
    def sphere_count(self) -> int:
        """Spheres listed and spawned [-]."""
        return self._native.sphere_count

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return self._native.duration

    @property
    def track_interval(self) -> float:
        """Interval between track samples [s] (``output.track_interval``)."""
        return self._native.track_interval

    def __repr__(self) -> str:
        return repr(self._native)


class Run:
    """What :func:`run` gives back.

    Attributes
    ----------
    tracks : DataFrame, one row per sphere and track sample: trackpy's ``frame, particle, x,
        y`` then ``t, z, vx, vy, vz`` (SI: s, m, m/s; frame = t / output.track_interval).
        ``trackpy.emsd(tracks, 1, 1 / interval, pos_columns=["x", "y"])`` reads it as it is.
    impacts : DataFrame, one row per sphere-plate impact: t [s], particle, v_in, v_out [m/s],
        energy_change [J], contact_time [s], mass [kg].
    deaths : DataFrame, one row per sphere that stopped bouncing: t [s], particle, cause
        (``fracture``, ``boiled_away``, ``lost``), impacts, mass [kg].
    summary : dict, ``leidenfrost run --json``'s object (spheres, impacts, mean bounce
        height, speeds, wall time, ...).
    frame_interval : the tracks' sample interval [s].
    rrd : the recording written, or None.
    """

    def __init__(self, summary, tracks, impacts, deaths, frame_interval, rrd):
        self.summary: Dict[str, Any] = summary
        self.tracks: pd.DataFrame = tracks
        self.impacts: pd.DataFrame = impacts
        self.deaths: pd.DataFrame = deaths
        self.frame_interval: float = frame_interval
        self.rrd: Optional[str] = rrd

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"Run({s['spheres']} spheres, {s['duration']:.3f} s simulated in "
            f"{s['wall_seconds']:.2f} s wall, {s['impacts']} impacts, "
            f"{len(self.tracks)} track rows)"
        )


def run(
    scene: Union[Scene, PathLike],
    duration: Optional[float] = None,
    fidelity: Optional[str] = None,
    rrd: Optional[PathLike] = None,
    threads: Optional[int] = None,
    progress: bool = True,
    *,
    cache_dir: Optional[PathLike] = None,
    camera: Optional[Dict[str, Any]] = None,
) -> Run:
    """Runs a scene in the many-sphere world, as ``leidenfrost run``, keeping its tables.

    Parameters
    ----------
    scene : a :class:`Scene`, or the path of a scene file. Its ``[output]`` paths are not
        written (the tables come back as DataFrames); give ``rrd`` for a recording.
    duration : simulated time [s] (default the scene's).
    fidelity : ``chain``, ``map``, ``restitution`` or ``auto`` (default the scene's).
    rrd : write a rerun recording (.rrd) of the whole run here.
    threads : worker threads for the contacts (default all cores; results do not depend on
        it).
    cache_dir : the response maps' cache (default as the command line's: $LEIDENFROST_CACHE,
        else $XDG_CACHE_HOME/leidenfrost, else ~/.cache/leidenfrost).
    camera : film the tracks instead: ``{"fps": 125, "width": 1024, "height": 1024,
        "metres_per_pixel": ...}`` (each optional; by default the plate fills the image with a
        5 % margin, its centre at the image centre). ``tracks`` is then trackpy's table as
        ``run --tracks-format trackpy`` writes it: frame, particle, x, y in the camera's pixels
        (y down) at its frames, the spheres it sees, and t = frame / fps [s].

    Ctrl-C stops the run within a world step, removes the recording begun and raises
    ``KeyboardInterrupt``.
    """
    if not isinstance(scene, Scene):
        scene = Scene.load(scene)
    rrd_path = os.fspath(rrd) if rrd is not None else None
    summary, rebuilt, tracks, impacts, deaths = _call(
        _native.run,
        scene._native,
        None if duration is None else float(duration),
        fidelity,
        rrd_path,
        threads,
        None if cache_dir is None else os.fspath(cache_dir),
        None if camera is None else json.dumps(camera),
        progress=progress,
    )
    if rebuilt is not None:
        warnings.warn(f"the response map was rebuilt: {rebuilt}", stacklevel=2)
    return Run(
        json.loads(summary),
        pd.DataFrame(tracks, copy=False),
        pd.DataFrame(impacts, copy=False),
        pd.DataFrame(deaths, copy=False),
        scene.track_interval if camera is None else 1.0 / float(camera.get("fps", 125.0)),
        rrd_path,
    )


def _as_pandas(df) -> pd.DataFrame:
    if isinstance(df, pd.DataFrame):
        return df
    if hasattr(df, "to_pandas"):  # polars, pyarrow
        return df.to_pandas()
    raise TypeError(f"a pandas or polars DataFrame, not {type(df).__name__}")


def _csv(df) -> bytes:
    """A table in one of the reader's two formats: the tool's (``t``, ``particle``/``id``,
    ``x``, ``y`` in s and m) or trackpy's (``frame``, ``particle``, ``x``, ``y`` in pixels)."""
    df = _as_pandas(df)
    cols = set(df.columns)
    if "t" in cols and ("particle" in cols or "id" in cols):
        out = pd.DataFrame(
            {
                "t": df["t"].to_numpy(),
                "id": df["particle" if "particle" in cols else "id"].to_numpy(),
                "x": df["x"].to_numpy(),
                "y": df["y"].to_numpy(),
            },
            copy=False,
        )
    elif {"frame", "particle", "x", "y"} <= cols:
        out = df[["frame", "particle", "x", "y"]]
    else:
        raise SceneError(
            "invalid tracks columns = "
            f"{list(df.columns)}: accepted range is trackpy's frame, particle, x, y "
            "(pixels) or the tool's t, particle, x, y (seconds, metres)"
        )
    buf = io.StringIO()
    out.to_csv(buf, index=False)
    return buf.getvalue().encode()


def track_stats(
    tracks,
    *others,
    names: Optional[Sequence[str]] = None,
    scene: Optional[Scene] = None,
    metres_per_pixel: Optional[float] = None,
    fps: Optional[float] = None,
    origin_px: Optional[Tuple[float, float]] = None,
    view_px: Optional[Tuple[int, int]] = None,
    diameter: Optional[float] = None,
    max_lag: Optional[int] = None,
    subtract_drift: bool = False,
    pair_cutoff: Optional[float] = None,
    pair_bin: Optional[float] = None,
    wavenumbers: Iterable[float] = (),
    cluster_distance: Optional[float] = None,
    structure_frames: Optional[int] = None,
    progress: bool = True,
    full: bool = False,
) -> Dict[str, Any]:
    """Statistics of tracks, as ``leidenfrost tracks --json``: MSD, VACF, speeds, g(r),
    contacts, S(k), hexatic order, F_s(k, t), clusters, collisions.

    ``tracks`` (and each of ``others``) is a DataFrame, pandas or polars: trackpy's (frame,
    particle, x, y in pixels: give ``metres_per_pixel`` and ``fps``, and ``origin_px``, the
    plate's centre pixel) or the tool's (:attr:`Run.tracks`, seconds and metres). The
    options are the command's flags; ``scene`` sets the arena (edge corrections, wall) and the
    sphere diameter.

    Returns the first table's statistics (a dict: ``msd``, ``vacf``, ``speed``, ``pair``,
    ...); with others, ``{"datasets": [...], "comparisons": [...]}``, each comparison the
    distances of a dataset's statistics from the first's. ``full=True`` always gives the
    latter.
    """
    tables = [tracks, *others]
    if names is None:
        names = [f"dataset {i}" for i in range(len(tables))]
    if len(names) != len(tables):
        raise ValueError(f"{len(names)} names for {len(tables)} tables")
    options = {
        "metres_per_pixel": metres_per_pixel,
        "fps": fps,
        "origin_px": None if origin_px is None else list(origin_px),
        "view_px": None if view_px is None else list(view_px),
        "diameter": diameter,
        "max_lag": max_lag,
        "subtract_drift": subtract_drift,
        "pair_cutoff": pair_cutoff,
        "pair_bin": pair_bin,
        "wavenumbers": list(wavenumbers),
        "cluster_distance": cluster_distance,
        "structure_frames": structure_frames,
    }
    text = _call(
        _native.track_stats,
        [(n, _csv(t)) for n, t in zip(names, tables)],
        json.dumps(options),
        None if scene is None else scene._native,
        progress=progress,
    )
    value = json.loads(text)
    if full or others:
        return value
    return value["datasets"][0]["stats"]


def msd(tracks, **options) -> pd.DataFrame:
    """The ensemble MSD of :func:`track_stats` as a DataFrame indexed by lag time [s], like
    ``trackpy.emsd``: columns msd [m^2], std_error [m^2], pairs."""
    m = track_stats(tracks, **options)["msd"]
    df = pd.DataFrame(
        {"msd": m["msd"], "std_error": m["std_error"], "pairs": m["pairs"]},
        index=pd.Index(m["lag_time"], name="lagt"),
    )
    return df


def render(
    scene: Union[Scene, PathLike],
    out: PathLike,
    *,
    truth: Optional[PathLike] = None,
    fps: Optional[float] = None,
    width: Optional[int] = None,
    height: Optional[int] = None,
    metres_per_pixel: Optional[float] = None,
    duration: Optional[float] = None,
    fidelity: Optional[str] = None,
    jitter_px: float = 0.0,
    pixel_noise: float = 0.0,
    blur: float = 0.0,
    seed: int = 1,
    threads: Optional[int] = None,
    cache_dir: Optional[PathLike] = None,
    progress: bool = True,
) -> Dict[str, Any]:
    """Renders the top-down video a camera films of a scene, as ``leidenfrost render``.

    ``out`` ends in ``.mp4`` (H.264) or names a new directory for PNG frames. ``truth``
    writes the ground truth in trackpy's format (frame, particle, x, y in pixels), which
    ``pandas.read_csv`` reads for :func:`calibrate_kicks` or :func:`track_stats`. The camera:
    ``fps`` (default 125), ``width`` x ``height`` pixels (default 1024, even), and
    ``metres_per_pixel`` (default: the plate fills the image with a 5 % margin); the plate's
    centre is the image centre. Noise: ``jitter_px`` (localisation), ``pixel_noise`` (grey
    levels), ``blur`` (the shutter's share of the frame interval).

    Returns the command's JSON (frames, camera, the run's summary). Interrupted, no file is
    left.
    """
    if not isinstance(scene, Scene):
        scene = Scene.load(scene)
    options = {
        "fps": fps,
        "width": width,
        "height": height,
        "metres_per_pixel": metres_per_pixel,
        "duration": duration,
        "fidelity": fidelity,
        "jitter_px": float(jitter_px),
        "pixel_noise": float(pixel_noise),
        "blur": float(blur),
        "seed": int(seed),
        "threads": threads,
        "cache_dir": None if cache_dir is None else os.fspath(cache_dir),
    }
    text = _call(
        _native.render,
        scene._native,
        os.fspath(out),
        None if truth is None else os.fspath(truth),
        json.dumps(options),
        progress=progress,
    )
    return json.loads(text)


def calibrate_kicks(
    video_df,
    scene: Union[Scene, PathLike],
    *,
    fps: Optional[float] = None,
    metres_per_pixel: Optional[float] = None,
    width: Optional[int] = None,
    height: Optional[int] = None,
    origin_px: Optional[Tuple[float, float]] = None,
    duration: Optional[float] = None,
    grid: Optional[int] = None,
    iterations: Optional[int] = None,
    repeats: Optional[int] = None,
    seed: Optional[int] = None,
    fraction_range: Optional[Tuple[float, float]] = None,
    retention_range: Optional[Tuple[float, float]] = None,
    max_lag: Optional[int] = None,
    fidelity: Optional[str] = None,
    cache_dir: Optional[PathLike] = None,
    progress: bool = True,
) -> Dict[str, Any]:
    """Fits the plate's lateral kicks (``kicks.fraction``, ``kicks.retention``) of ``scene``
    to filmed tracks, as ``leidenfrost calibrate-kicks``.

    ``video_df``: trackpy's DataFrame (frame, particle, x, y in pixels, with ``fps`` and
    ``metres_per_pixel``; ``width`` and ``height`` give the camera's field of view, the plate's
    centre at the image centre unless ``origin_px``) or the tool's tracks. The search: a grid
    of ``grid`` points per parameter, then ``iterations`` of Nelder-Mead, ``repeats`` fits with
    seeds from ``seed``, each evaluation a run of ``duration`` [s] (defaults the command's).

    Returns the command's JSON: ``fit`` holds fraction, retention, their uncertainties, the
    distances and the goodness of the fit.
    """
    if not isinstance(scene, Scene):
        scene = Scene.load(scene)
    options = {
        "metres_per_pixel": metres_per_pixel,
        "fps": fps,
        "width": width,
        "height": height,
        "origin_px": None if origin_px is None else list(origin_px),
        "duration": duration,
        "grid": grid,
        "iterations": iterations,
        "repeats": repeats,
        "seed": seed,
        "fraction_range": None if fraction_range is None else list(fraction_range),
        "retention_range": None if retention_range is None else list(retention_range),
        "max_lag": max_lag,
        "fidelity": fidelity,
        "cache_dir": None if cache_dir is None else os.fspath(cache_dir),
    }
    text = _call(
        _native.calibrate_kicks,
        ("video", _csv(video_df)),
        scene._native,
        json.dumps(options),
        progress=progress,
    )
    value = json.loads(text)
    warning = value["fit"].get("goodness", {}).get("warning")
    if warning:
        warnings.warn(warning, stacklevel=2)
    return value
