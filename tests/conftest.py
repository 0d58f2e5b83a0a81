import os

# Tests measure behaviour, not speed: keep numba's thread pool small and deterministic.
os.environ.setdefault("NUMBA_NUM_THREADS", "2")
