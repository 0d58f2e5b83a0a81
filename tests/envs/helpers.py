"""Checks shared by the env tests."""

import numpy as np
import pytest


def assert_vector_equals_singles(venv, singles, seed: int, steps: int) -> int:
    """Step a vector env and one single env per world with the same random actions: world b
    reset with ``seed`` must equal a single env reset with ``seed + b`` at every step, final
    observations and episode returns included. Returns how many episodes ended."""
    vobs, _ = venv.reset(seed=seed)
    sobs = [e.reset(seed=seed + b)[0] for b, e in enumerate(singles)]
    assert np.allclose(vobs, np.array(sobs))
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(steps):
        a = rng.uniform(-1, 1, (len(singles), 2)).astype(np.float32)
        vobs, vr, vterm, vtrunc, vinfo = venv.step(a)
        for b, e in enumerate(singles):
            o, r, term, trunc, info = e.step(a[b])
            if term or trunc:
                ended += 1
                assert vinfo["_final_obs"][b] and np.allclose(vinfo["final_obs"][b], o)
                assert vinfo["episode"]["return"][b] == pytest.approx(info["episode"]["return"])
                o, _ = e.reset()
            assert np.allclose(vobs[b], o) and vr[b] == pytest.approx(r)
            assert (vterm[b], vtrunc[b]) == (term, trunc)
    return ended
