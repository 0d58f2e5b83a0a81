"""Where the stacked learner's time goes: a fixed part and a part per run (docs/agents.md).

Times one SAC update of one run and of an R-run :class:`~alongside.agents.SACStack` (the
cases of ``bench learn``: sac-v1 on ``--net``, random transitions, sampling included) at a
batch of 8, where the arithmetic is negligible, and at ``bench learn``'s batch of 128, in
interleaved rounds on one thread; medians over rounds. glibc's heap is kept mapped between
updates (``mallopt``, Linux with glibc): otherwise a process that has allocated nothing larger
before meets each stacked update's ~1 MiB activations as fresh pages (hundreds of page faults
per update), which ``bench learn``'s process, with its larger cases, and a training process do
not (docs/agents.md). From them:

- ``fixed_ms``: the stacked update at batch 8: dispatch and Python, and the work that scales
  with the runs' weights rather than with the batch (Adam and the Polyak average over R runs'
  parameters, the weight-gradient products), which still grows with R;
- ``per_run_ms``: what batch 128 adds over batch 8, per run (the arithmetic and memory traffic
  that grow with the runs);
- ``stack_ratio``: R runs' updates/s summed over one run's, at batch 128 (``bench learn``'s figure);
- ``ceiling``: one run's update at 128 over ``per_run_ms``, a bound that no number of runs
  can pass while the per-run part stays what it is (the weight-sized work in ``fixed_ms`` only
  lowers the real limit).

Run: ``python benchmarks/stack_bound.py [--net nav-mlp-64] [--runs 8] [--rounds 5]`` (prints JSON).
"""

import argparse
import ctypes
import json
import platform
import statistics
import time

import torch

import alongside.experiments.bench_learn as bench

SMALL = 8


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--net", default="nav-mlp-64", choices=list(bench.NETS))
    parser.add_argument("--runs", type=int, default=bench.STACK_RUNS)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    if platform.libc_ver()[0] == "glibc":  # M_MMAP_THRESHOLD 32 MiB, M_TRIM_THRESHOLD 256 MiB
        libc = ctypes.CDLL(None)
        libc.mallopt(-3, 32 << 20)
        libc.mallopt(-1, 256 << 20)
    full = bench.BATCH
    cases = {"one": bench._ours("v1", args.net), "stack": bench._stacked("v1", args.net, args.runs)}
    ms: dict[tuple[str, int], list[float]] = {}
    for _ in range(args.rounds):
        for batch in (SMALL, full):
            bench.BATCH = batch  # read by the cases' sampling at call time
            for name, fn in cases.items():
                n = 10 if name == "stack" else 40
                fn(2)  # warm at this batch size
                start = time.perf_counter()
                fn(n)
                ms.setdefault((name, batch), []).append((time.perf_counter() - start) / n * 1e3)
    bench.BATCH = full
    med = {k: statistics.median(v) for k, v in ms.items()}
    per_run = (med[("stack", full)] - med[("stack", SMALL)]) / args.runs
    print(json.dumps({
        "benchmark": "stack-bound", "net": args.net, "runs": args.runs, "batch": full,
        "one_ms": {str(b): round(med[("one", b)], 2) for b in (SMALL, full)},
        "stack_ms": {str(b): round(med[("stack", b)], 2) for b in (SMALL, full)},
        "fixed_ms": round(med[("stack", SMALL)], 2), "per_run_ms": round(per_run, 3),
        "stack_ratio": round(args.runs * med[("one", full)] / med[("stack", full)], 2),
        "ceiling": round(med[("one", full)] / per_run, 2),
    }))  # fmt: skip


if __name__ == "__main__":
    main()
