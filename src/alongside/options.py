"""Argument types of the command line (argparse ``type=`` callables): one clear message for a
bad value, raised as ``argparse.ArgumentTypeError`` so that argparse names the option. Every
command-line entry point (``alongside``, the ROS nodes' parsers) shares them."""

from __future__ import annotations

import argparse
import os

__all__ = ["ros_arg", "path_arg", "number_arg", "count_arg", "retries_arg", "positive_arg", "seed_arg", "threads_arg",
           "jobs_arg", "seeds_arg", "names_arg", "MAX_SEEDS", "JOB_BYTES"]

MAX_SEEDS = 1000  # seeds of one reproduction: each trains every row again (the thesis ran three)
JOB_BYTES = 1_000_000_000  # a training worker's memory (torch, the envs, a replay buffer): bounds --jobs


def ros_arg(text: str) -> str:
    """A ROS remapping or private parameter, NAME:=VALUE."""
    name, sep, _ = text.partition(":=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME:=VALUE (e.g. scan:=/base_scan or _rate:=15)")
    return text


def path_arg(text: str) -> str:
    """A path option: refuses an empty or blank one (which would mean the current folder), and
    one with a NUL or a line break."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path; give a folder or file name")
    if any(c in text for c in "\x00\n\r"):
        raise argparse.ArgumentTypeError(f"{text!r} holds a NUL or a line break; give a plain path")
    return text


def names_arg(text: str) -> str:
    """A comma-separated list of names (``--only follow,dynamic``): refuses an empty list and an
    empty name in it."""
    names = [t.strip() for t in text.split(",")]
    if not text.strip() or not all(names):
        raise argparse.ArgumentTypeError(f"{text!r} has an empty name; give comma-separated names, e.g. follow,dynamic")
    return ",".join(names)


def number_arg(text: str, cast: type, what: str, low: float, low_ok: bool) -> float:
    """One parser for the numeric options: ``cast`` of the text, finite, above ``low``."""
    try:
        x = cast(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
    if x != x or x in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"{x}: must be a finite number")
    if not (x >= low if low_ok else x > low):
        raise argparse.ArgumentTypeError(f"{x}: must be {'≥' if low_ok else '>'} {low:g}")
    return x


def count_arg(text: str) -> int:
    """A positive whole number option (episodes, seeds, jobs)."""
    return number_arg(text, int, "a whole number", 1, True)


def retries_arg(text: str) -> int:
    """A whole number ≥ 0 (times a failed run is retried)."""
    return number_arg(text, int, "a whole number", 0, True)


def positive_arg(text: str) -> float:
    """A positive number option (a rate in Hz, a time in s, a speed-up factor)."""
    return number_arg(text, float, "a number", 0, False)


def _bounded(text: str, low: int, high: int, why: str) -> int:
    x = number_arg(text, int, "a whole number", low, True)
    if x > high:
        raise argparse.ArgumentTypeError(f"{x}: at most {high:,} ({why})")
    return x


def steps_arg(text: str) -> int:
    """A budget in env steps: a whole number from 0 (none) to 10⁹."""
    return _bounded(text, 0, 10**9, "a budget in env steps")


def seed_arg(text: str) -> int:
    """A seed: a whole number ≥ 0 (numpy's SeedSequence takes no negative one)."""
    return number_arg(text, int, "a whole number", 0, True)


def threads_arg(text: str) -> int:
    """Threads: 1 to this machine's cores."""
    cores = os.cpu_count() or 1
    return _bounded(text, 1, cores, f"this machine has {cores} cores")


def _memory() -> int:
    """Bytes of this machine's memory (8 GB where it cannot be read)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def jobs_arg(text: str) -> int:
    """Training workers at once: each is a process of its own, so at most what half the memory
    holds (the budget of ``alongside.limits.memory_budget``)."""
    most = max(1, _memory() // 2 // JOB_BYTES)
    return _bounded(text, 1, most, f"each worker takes about 1 GB; this machine can give {most}")


def seeds_arg(text: str) -> int:
    """Seeds of a reproduction: 1 to MAX_SEEDS."""
    return _bounded(text, 1, MAX_SEEDS, "every seed trains each row again")
