"""`alongside report`: a saved report's claims re-decided from its JSON, through the command line."""

import json
import shutil
from pathlib import Path

from alongside.cli import main

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"


def test_report_redecides_a_copy_to_what_is_committed(tmp_path, capsys):
    shutil.copy(RESULTS / "following.json", tmp_path / "following.json")
    # its per-episode values beside it: the bootstrap over episodes grouped by seed decides from them
    shutil.copy(RESULTS / "following_episodes.json", tmp_path / "following_episodes.json")
    assert main(["report", str(tmp_path / "following.json")]) == 0
    got = json.loads((tmp_path / "following.json").read_text())["claims"]
    want = json.loads((RESULTS / "following.json").read_text())["claims"]
    assert [c["decision"] for c in got] == [c["decision"] for c in want]
    assert (tmp_path / "following.md").exists() and "held" in capsys.readouterr().out


def test_report_refuses_a_file_that_is_no_report(tmp_path, capsys):
    (tmp_path / "x.json").write_text("{}")
    assert main(["report", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "Fix:" in err and "\n" not in err.strip()
