"""Small world builders shared by the simulator tests."""

import numpy as np

from alongside import sim

ROOM = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)


def world(circles=(), boxes=(), segments=ROOM, humans=(), pose=(5.0, 5.0, 0.0), seed=0, batch=1):
    """B identical worlds with the given obstacles; robot at pose."""
    geometry = sim.make_geometry([np.array(circles, float).reshape(-1, 3)] * batch,
                                 [np.array(boxes, float).reshape(-1, 5)] * batch,
                                 [np.array(segments, float).reshape(-1, 4)] * batch)
    hs = sim.make_humans(batch, [[dict(h) for h in humans] for _ in range(batch)])
    _, rng_state = sim.seed_worlds(seed, batch)
    state = sim.make_state(geometry, hs, rng_state)
    state.robot.pose[:] = pose
    return state
