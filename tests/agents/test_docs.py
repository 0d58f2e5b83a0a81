"""docs/agents.md stays in step with the code: its example runs, every config field is listed."""

import dataclasses
import pathlib
import re

import pytest

from alongside.agents import DQNConfig, SACConfig

DOC = pathlib.Path(__file__).parents[2] / "docs" / "agents.md"


def test_minimal_loop_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    example = next(b for b in blocks if "UpdateSchedule.episode_end" in b and "for t in" in b)
    namespace: dict = {}
    exec(compile(example, str(DOC), "exec"), namespace)  # noqa: S102 - our own docs
    assert namespace["agent"].updates > 0


@pytest.mark.parametrize("config", [SACConfig, DQNConfig])
def test_every_config_field_is_documented_with_help(config):
    text = DOC.read_text()
    for f in dataclasses.fields(config):
        assert f"| `{f.name}` |" in text, f"{config.__name__}.{f.name} missing from docs"
        assert f.metadata.get("help"), f"{config.__name__}.{f.name} has no help text"
