"""The Python examples in README.md and docs/python.md run as printed."""

import os
import re

import pytest


def python_blocks(path):
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


@pytest.mark.parametrize("document", ["README.md", "docs/python.md"])
def test_documented_examples_run(document, source_dir, monkeypatch, capsys):
    blocks = python_blocks(source_dir / document)
    assert blocks, f"no python block in {document}"
    monkeypatch.chdir(source_dir)  # the examples name files relative to the repository
    for code in blocks:
        exec(compile(code, document, "exec"), {})
    assert "optimal" in capsys.readouterr().out


def documented_summary_rows(source_dir):
    """The rows of docs/scenario-format.md's summary.json table: (keys of the first column,
    the rest of the row)."""
    text = (source_dir / "docs" / "scenario-format.md").read_text()
    section = text.split("### `summary.json`", 1)[1].split("\n### ", 1)[0]
    rows = []
    for line in section.splitlines():
        if line.startswith("| `"):
            _, first, rest = line.split("|", 2)
            rows.append((re.findall(r"`([a-z0-9_]+)`", first), rest))
    return rows


def test_summary_keys_are_documented(source_dir):
    """scenario-format.md lists exactly the keys pathmpc-sim writes, the obstacles' too."""
    import pathmpc
    summary = pathmpc.run_scenario(str(source_dir / "examples" / "scenarios" /
                                       "thesis_obstacles.json"),
                                   ["simulation.distance_m=3"])["summary"]
    rows = documented_summary_rows(source_dir)
    documented = [key for keys, _ in rows for key in keys]
    assert sorted(documented) == sorted(summary)
    obstacles_row = next(rest for keys, rest in rows if keys == ["obstacles"])
    assert summary["obstacles"]
    for key in summary["obstacles"][0]:
        assert f"`{key}`" in obstacles_row, key
