"""How long our attending learner (bench train's settings, ``bench_train.OURS``) takes to a working
policy (≥ 90 % of the 20 validation starts),
with one laser CNN per network or one shared CNN (``laser_shared``), side by side on the two
cores. Prints one JSON object (docs/agents.md quotes it):

    .venv/bin/python benchmarks/attend_time_to_bar.py --seed 0 --budget 1200
"""

import argparse
import json
import multiprocessing as mp
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from alongside.experiments.bench_train import Budget, _ours


def case(args):
    shared, seed, budget, root = args
    from alongside.experiments.train import use_threads

    use_threads(1)
    row = _ours("attend", seed, budget, Path(root) / f"shared{int(shared)}", laser_shared=shared)
    return {"laser_shared": shared, **row}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=float, default=1200.0, help="training seconds per case")
    parser.add_argument("--slice", type=float, default=60.0, help="training seconds between checks")
    args = parser.parse_args()
    budget = Budget(slice_s={"attend": args.slice}, budget_s={"attend": args.budget}, nav_episodes=30,
                    attend_starts=20)
    with tempfile.TemporaryDirectory(prefix="attend-bar-") as root:
        with ProcessPoolExecutor(max_workers=2, mp_context=mp.get_context("spawn")) as pool:
            rows = list(pool.map(case, [(False, args.seed, budget, root), (True, args.seed, budget, root)]))
    print(json.dumps({"benchmark": "attend-time-to-bar", "bar": 0.9, "rows": rows}))


if __name__ == "__main__":
    main()
