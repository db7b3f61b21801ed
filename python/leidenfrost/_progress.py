"""Progress of long calls: a tqdm bar when tqdm is installed and progress is asked for."""

from __future__ import annotations

from typing import Callable, Optional


class _Bars:
    """One tqdm bar per piece of work the library reports (a map's build, the run), the
    outermost when several are under way."""

    def __init__(self, tqdm) -> None:
        self._tqdm = tqdm
        self._bar = None
        self._piece: Optional[int] = None

    def __call__(self, what: str, done: int, of: int, piece: int) -> None:
        if self._bar is None or piece != self._piece:
            self.close()
            self._bar = self._tqdm(total=of, desc=what, leave=False)
            self._piece = piece
        self._bar.n = min(done, of)
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def bars(progress: bool) -> Optional[Callable[[str, int, int], None]]:
    """A progress callback, or None: progress not asked for, or tqdm not installed."""
    if not progress:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return _Bars(tqdm)


def close(cb) -> None:
    if cb is not None:
        cb.close()
