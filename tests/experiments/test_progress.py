"""Progress output that is not a terminal: plain lines now and then, no redrawn bar."""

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
