"""Progress output that is not a terminal, and reuse of run folders made by older revisions."""

import io

from alongside.experiments.train import LogProgress


def test_log_progress_prints_plain_lines_at_most_every_interval():
    out = io.StringIO()
    bar = LogProgress(1000, every=3600.0, file=out)
    for _ in range(500):
        bar.update(1)
        bar.set_postfix(success="0.50")
    assert out.getvalue() == ""  # within the interval: nothing
    bar.every = 0.0
    bar.update(100)
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in out.getvalue()
    assert lines[0].startswith("600/1000 episodes (60 %)") and lines[0].endswith("success=0.50")


def test_a_run_made_before_a_field_existed_matches_its_default(tmp_path):
    import dataclasses
    import json

    import pytest

    from alongside.experiments.config import FollowTrainConfig
    from alongside.experiments.pool import check_run_folder

    cfg = FollowTrainConfig(method="sac-attending")
    old = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in ("pedestrians", "intrusion_penalty")}
    (tmp_path / "config.json").write_text(json.dumps(old))
    check_run_folder(tmp_path, cfg)  # the missing fields' defaults are what the run was made with
    with pytest.raises(ValueError, match="pedestrians"):
        check_run_folder(tmp_path, dataclasses.replace(cfg, pedestrians=3))
