"""alongside: train a mobile robot to navigate to a person and walk at his side, in a fast
batched 2D simulator (Dewa 2021, "Policy Integration for Person-Following Robot Training
Using Deep Reinforcement Learning")."""

import os as _os
import tempfile as _tempfile

__version__ = "0.1.0"
__all__ = ["__version__"]


def _numba_cache_dir() -> None:
    """numba caches compiled kernels beside the sources; where the package folder is read-only
    (a system install), cache them under the user's cache folder instead of failing with
    "cannot cache function". NUMBA_CACHE_DIR, when set, is left alone."""
    if "NUMBA_CACHE_DIR" in _os.environ or _os.access(_os.path.dirname(__file__), _os.W_OK):
        return
    base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
    for folder in (_os.path.join(base, "alongside", "numba"), _os.path.join(_tempfile.gettempdir(), "alongside-numba")):
        try:
            _os.makedirs(folder, exist_ok=True)
        except OSError:
            continue
        if _os.access(folder, _os.W_OK):
            _os.environ["NUMBA_CACHE_DIR"] = folder
            return


_numba_cache_dir()
