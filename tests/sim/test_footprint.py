"""The robot's contact footprint (docs/simulator.md, "Robot profiles" and "Contact"): the
default robot (a 0.30 m disc) moves bit for bit as it did before footprints of several discs
existed; a rectangle is covered by discs along its axis that hold every point of it, and the
tick stops it at its own edges (front, rear, corners turning in place, sides against people)."""

import hashlib

import numpy as np

from alongside import sim
from alongside.sim.build import state_from_maps
from alongside.sim.field import FieldParams, generate_scene
from alongside.sim.maps import load_map
from tests.sim.helpers import world

P = sim.SimParams()

# SHA-256 of the rollout below, recorded with the single-disc contact code before footprints
# existed (fetch's disc must give exactly these bits)
FETCH_ROLLOUT = "137bb0ae4c1986d88a430255eac2d3aa9be98127956754b3100abadebb3a0136"


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _fetch_rollout() -> str:
    """Seeded random driving among every kind of body and person: shipped maps (APF crowd,
    scripted walkers), field scenes with social-force and ORCA crowds, and small rooms where the
    robot drives into a wall, a box, a pillar and a standing person; ticks and stc actions."""
    specs = [load_map("follow-crowd"), load_map("corridor"),
             generate_scene("corridor", 200_001, FieldParams(crowd_kind="sfm")),
             generate_scene("doorway", 200_002, FieldParams(crowd_kind="orca"))]
    state, _ = state_from_maps(specs, seed=11)
    rooms = [world(pose=(9.0, 5.0, 0.1)), world(boxes=[(7.0, 5.0, 1.0, 2.0, 0.4)], pose=(5.0, 5.2, 0.0)),
             world(circles=[(5.0, 7.0, 0.4)], pose=(5.0, 5.0, 1.5)),
             world(humans=[dict(x=3.5, y=5.0, heading=0.0)], pose=(5.0, 5.1, np.pi))]
    rng = np.random.default_rng(3)
    contacts = np.zeros(1 + len(rooms), np.int64)
    parts = []
    for s_i, st in enumerate([state, *rooms]):
        for t in range(240):
            if t % 15 == 0:  # the small rooms' robots head for their bodies first
                w_max = 1.2 if s_i == 0 or t >= 150 else 0.1
                st.robot.cmd[:] = np.column_stack([rng.uniform(0.2 if s_i else -0.3, 0.75, st.batch),
                                                   rng.uniform(-w_max, w_max, st.batch)])
            sim.tick(st, P)
            contacts[s_i] += int(st.robot.contact.sum())
        for _ in range(5):
            sim.advance(st, P, sim.StepSpec(), np.zeros((st.batch, 2)), np.full(st.batch, -1.0))
        parts += [st.robot.pose, st.robot.vel, st.robot.odom, st.humans.pose, st.humans.vel]
    assert (contacts[1:] > 0).all()  # every small room's robot met its body
    return _digest(contacts, *parts)


def test_fetch_moves_bit_for_bit_as_before_footprints():
    assert _fetch_rollout() == FETCH_ROLLOUT
