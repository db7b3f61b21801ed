"""Type stubs of the package leidenfrost (see its module docstring and each function's)."""

import os
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import pandas as pd

PathLike = Union[str, os.PathLike[str]]

__version__: str

class SceneError(ValueError):
    """Bad input: a scene key, a model parameter or an option outside its accepted range."""

def model_keys() -> List[str]: ...
def impact(
    height: float = 0.035,
    hot: bool = True,
    *,
    n_auto: bool = False,
    trace: bool = False,
    trace_interval: float = 2e-6,
    progress: bool = True,
    **model: Any,
) -> Dict[str, Any]: ...
def sweep(
    from_height: float = 0.002,
    to_height: float = 0.1,
    points: int = 40,
    *,
    n_auto: bool = False,
    progress: bool = True,
    full: bool = False,
    **model: Any,
) -> Any: ...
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
) -> Any: ...

class Scene:
    @classmethod
    def load(cls, path: PathLike) -> Scene: ...
    @classmethod
    def from_toml(cls, text: str, source: str = "<string>") -> Scene: ...
    def set(self, key: str, value: Any) -> Scene: ...
    def get(self, key: str) -> Any: ...
    def copy(self) -> Scene: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @property
    def source(self) -> str: ...
    @property
    def changed(self) -> List[str]: ...
    @property
    def sphere_count(self) -> int: ...
    @property
    def duration(self) -> float: ...
    @property
    def track_interval(self) -> float: ...

class Run:
    summary: Dict[str, Any]
    tracks: pd.DataFrame
    impacts: pd.DataFrame
    deaths: pd.DataFrame
    frame_interval: float
    rrd: Optional[str]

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
) -> Run: ...
def track_stats(
    tracks: Any,
    *others: Any,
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
) -> Dict[str, Any]: ...
def msd(tracks: Any, **options: Any) -> pd.DataFrame: ...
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
) -> Dict[str, Any]: ...
def calibrate_kicks(
    video_df: Any,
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
) -> Dict[str, Any]: ...
