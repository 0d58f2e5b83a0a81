"""bench learn's cases: each builds and makes updates (the timing itself is the benchmark's)."""

import pytest

from alongside.bench import learn as bench_learn


@pytest.mark.parametrize("dtype", ["auto", "bfloat16"])
def test_the_one_run_and_stacked_cases_update(dtype):
    one = bench_learn._ours("v1", "nav-mlp-64", dtype)
    stack = bench_learn._stacked("v2", "nav-mlp-64", 2, dtype)
    one(2)
    stack(2)



def test_the_sb3_case_updates_and_leaves_no_log_folder(tmp_path, monkeypatch):
    import tempfile

    pytest.importorskip("stable_baselines3")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    bench_learn._sb3("nav-mlp-64")(2)
    assert not list(tmp_path.glob("SB3-*"))  # SB3's configure(None, ...) would make tmp/SB3-<date>
