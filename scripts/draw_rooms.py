"""Draw sampled procedural rooms into docs/img/rooms/ (the pictures of docs/maps.md, "Procedural
rooms"): one room of each navigation suite category and of the attending and following suites,
all from the fixed validation suites (alongside.sim.procgen.generated_suite).

Run from the repository root:  .venv/bin/python scripts/draw_rooms.py [--out docs/img/rooms]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))  # works from a plain checkout, installed or not

from alongside.sim.procgen import SUITE_CATEGORIES, generated_suite  # noqa: E402
from alongside.sim.render import draw_map  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "rooms", help="output folder")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for task in ("nav", "attend", "follow"):
        suite = generated_suite(task, 2 * len(SUITE_CATEGORIES[task]))
        for name, _, _ in SUITE_CATEGORIES[task]:
            room = next(r for r in suite if r.name.startswith(name + "-"))
            path = args.out / f"{task}-{name}.png"
            draw_map(room, path)
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
