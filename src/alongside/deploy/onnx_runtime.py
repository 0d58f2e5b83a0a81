"""Running an exported follower or policy (``alongside export``'s ONNX file) with onnxruntime,
and reading its ``alongside.*`` metadata. Only the ROS nodes' ONNX backend needs this; the
export itself is :mod:`alongside.deploy.export`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from alongside.limits import read_file

__all__ = ["OnnxPolicy", "read_metadata", "metadata_robot", "MAX_BYTES"]

MAX_BYTES = 200_000_000  # bytes of an exported file (the shipped follower's is a few MB)
OLD_ROBOT = "fetch"  # the robot of a file exported before the metadata named one: every policy then drove the Fetch


def _model_bytes(path: str | Path) -> bytes:
    """The file's bytes: a regular file under the cap (a FIFO or /dev/zero is refused at once)."""
    return read_file(path, what="ONNX file", max_bytes=MAX_BYTES, text=False)


def _bad_file(path, exc: Exception) -> ValueError:
    detail = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else type(exc).__name__
    return ValueError(f"--onnx {path}: not a readable ONNX file ({detail}). Fix: it is empty, truncated or not "
                      f"an ONNX model; write it again with `alongside export RUN --onnx {path}`.")


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The ``alongside.*`` metadata of an exported file, decoded (kind, inputs, bounds, ...)."""
    import onnx

    data = _model_bytes(path)
    try:
        model = onnx.load_model_from_string(data)
        return {p.key.removeprefix("alongside."): json.loads(p.value) for p in model.metadata_props
                if p.key.startswith("alongside.")}
    except Exception as exc:  # onnx raises DecodeError and friends, json ValueError
        raise _bad_file(path, exc) from None


def metadata_robot(md: dict[str, Any]) -> str:
    """The robot profile (name or file) an exported policy was trained for: its ``alongside.robot``,
    ``fetch`` for a file written before exports recorded it."""
    return str(md.get("robot", OLD_ROBOT))


class OnnxPolicy:
    """An exported file run by onnxruntime on one CPU thread: ``__call__(**inputs)`` → a dict
    of outputs by name (float32 inputs, shape (B, width)); ``metadata`` its ``alongside.*``
    metadata, ``robot`` the robot profile it was trained for (:func:`metadata_robot`)."""

    def __init__(self, path: str | Path) -> None:
        try:
            import onnxruntime as ort
        except ImportError as exc:
            raise ValueError(f"{path}: {exc}. Fix: pip install -c constraints.txt -e '.[deploy]'.") from None
        if not Path(path).exists():
            raise ValueError(f"--onnx {path}: no such file. Fix: write it with `alongside export RUN --onnx {path}`.")
        data = _model_bytes(path)
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = opts.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(data, opts, providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime's InvalidProtobuf, Fail, InvalidGraph ...
            raise _bad_file(path, exc) from None
        self.metadata = read_metadata(path)
        self.robot = metadata_robot(self.metadata)
        self.outputs = [o.name for o in self.session.get_outputs()]

    def __call__(self, **inputs: np.ndarray) -> dict[str, np.ndarray]:
        feed = {k: np.ascontiguousarray(v, np.float32) for k, v in inputs.items()}
        return dict(zip(self.outputs, self.session.run(self.outputs, feed)))
