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
