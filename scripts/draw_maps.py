"""Draw every shipped map into docs/img/maps/NAME.png, and the example map of docs/maps.md into
docs/img/maps/example.png (the pictures in docs/maps.md; never drawn by hand).

Run from the repository root:  .venv/bin/python scripts/draw_maps.py [--out docs/img/maps]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))  # works from a plain checkout, installed or not

from alongside.sim.maps import available_maps, load_map, parse_map  # noqa: E402
from alongside.sim.render import draw_map  # noqa: E402

DOC = ROOT / "docs" / "maps.md"
EXAMPLE = re.compile(r"<!-- example-map -->\s*```yaml\n(.*?)```", re.S)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "maps", help="output folder")
    args = parser.parse_args(argv)
    for name in available_maps():
        path = args.out / f"{name}.png"
        draw_map(load_map(name), path)
        print(path)
    found = EXAMPLE.search(DOC.read_text(encoding="utf-8"))
    if found is None:
        print(f"{DOC}: no '<!-- example-map -->' yaml block found", file=sys.stderr)
        return 1
    path = args.out / "example.png"
    draw_map(parse_map(found.group(1), source=f"{DOC} (example)"), path)
    print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
