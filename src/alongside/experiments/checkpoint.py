"""Atomic, safely loaded checkpoints.

Files are written to a temporary name, flushed to disk and renamed over the old one, so a crash
never leaves a half-written checkpoint. They are read with ``torch.load(weights_only=True)``:
tensors, numbers, strings and plain containers only, never arbitrary pickled code, so a
checkpoint handed over by someone else cannot run code on load.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch

__all__ = ["FORMAT", "save_checkpoint", "load_checkpoint", "atomic_write_text", "atomic_write_json", "dumps_json",
           "json_safe", "np_to_torch", "torch_to_np"]

FORMAT = "alongside-checkpoint"
VERSION = 1


def atomic_write_text(path: str | Path, text: str) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def json_safe(tree: Any) -> Any:
    """A copy of ``tree`` that strict JSON parsers accept: NaN and ±inf → None, numpy scalars
    and arrays → Python numbers and lists, tuples → lists (recursively)."""
    if isinstance(tree, dict):
        return {str(k): json_safe(v) for k, v in tree.items()}
    if isinstance(tree, (list, tuple)):
        return [json_safe(v) for v in tree]
    if isinstance(tree, np.ndarray):
        return json_safe(tree.tolist())
    if isinstance(tree, np.generic):
        tree = tree.item()
    if isinstance(tree, float) and not math.isfinite(tree):
        return None
    return tree


def dumps_json(tree: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``tree`` (see :func:`json_safe`): never NaN or Infinity."""
    return json.dumps(json_safe(tree), indent=indent, allow_nan=False)


def atomic_write_json(path: str | Path, tree: Any, indent: int | None = 2) -> None:
    """Write ``tree`` as strict JSON, atomically."""
    atomic_write_text(path, dumps_json(tree, indent))


def np_to_torch(tree: Any) -> Any:
    """numpy arrays → tensors (uint64 as an int64 view), recursively."""
    if isinstance(tree, np.ndarray):
        if tree.dtype == np.uint64:
            return {"__uint64__": torch.from_numpy(tree.view(np.int64).copy())}
        return torch.from_numpy(np.ascontiguousarray(tree).copy())
    if isinstance(tree, dict):
        return {k: np_to_torch(v) for k, v in tree.items()}
    if isinstance(tree, (list, tuple)):
        return type(tree)(np_to_torch(v) for v in tree)
    if isinstance(tree, np.generic):
        return tree.item()
    return tree


def torch_to_np(tree: Any) -> Any:
    if isinstance(tree, dict) and set(tree) == {"__uint64__"}:
        return tree["__uint64__"].numpy().view(np.uint64)
    if isinstance(tree, dict):
        return {k: torch_to_np(v) for k, v in tree.items()}
    if isinstance(tree, torch.Tensor):
        return tree.numpy()
    if isinstance(tree, list):
        return [torch_to_np(v) for v in tree]
    return tree


def save_checkpoint(path: str | Path, payload: dict[str, Any]) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        torch.save({"format": FORMAT, "version": VERSION, **payload}, fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def load_checkpoint(path: str | Path, kind: str | None = None) -> dict[str, Any]:
    """Load and check a checkpoint; every failure is a ValueError naming the file and the fix."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such checkpoint. Fix: point to a run folder that has one.")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, garbage, or a pickle with code in it
        raise ValueError(f"{path}: cannot be read as a checkpoint ({type(exc).__name__}: {str(exc)[:200]}). "
                         "Fix: it is truncated, corrupt or not an alongside checkpoint; delete it to start "
                         "the run afresh, or restore a good copy.") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path}: not an alongside checkpoint (field 'format' missing). Fix: use a file written by alongside.")
    if data.get("version") != VERSION:
        raise ValueError(f"{path}: checkpoint version {data.get('version')} is not {VERSION}. Fix: retrain with this release.")
    if kind is not None and data.get("kind") != kind:
        raise ValueError(f"{path}: field 'kind' is {data.get('kind')!r}, expected {kind!r}. Fix: load it with the matching command.")
    return data
