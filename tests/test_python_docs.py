"""The examples of docs/python.md and of the README's Python section run as written: each
``python`` block in order, in one namespace, in a scratch folder, under a private Xvfb (the
windows are real); a block followed by "prints" and an indented block must print exactly that."""

from __future__ import annotations

import contextlib
import io
import os
import re

import pytest

from app_harness import private_display

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLOCK = re.compile(r"```python\n(.*?)```\n(?:\nprints\n\n((?:    [^\n]*\n|\n)+))?", re.S)


def examples(path: str, after: str | None = None) -> list[tuple[str, str | None]]:
    """[(code, what it prints or None)] of the file's python blocks (those after heading ``after``)."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    if after is not None:
        text = text[text.index(after) :]
        text = text[: text.find("\n## ", 1) if "\n## " in text[1:] else None]
    found = []
    for match in BLOCK.finditer(text):
        printed = match.group(2)
        if printed is not None:
            printed = "\n".join(line[4:] for line in printed.rstrip("\n").split("\n")) + "\n"
        found.append((match.group(1), printed))
    return found


@pytest.mark.parametrize("document,after", [("docs/python.md", None), ("README.md", "## Building scenes in Python")])
def test_the_documented_examples_run(tmp_path, monkeypatch, document, after):
    blocks = examples(os.path.join(ROOT, document), after)
    assert len(blocks) >= (6 if after is None else 1)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__docs__"}
    with private_display():
        try:
            for number, (code, printed) in enumerate(blocks):
                out = io.StringIO()
                with contextlib.redirect_stdout(out):
                    exec(compile(code, f"{document} block {number + 1}", "exec"), namespace)
                if printed is not None:
                    assert out.getvalue() == printed, f"{document} block {number + 1}"
        finally:
            for value in namespace.values():  # a window left open by a failed block
                if type(value).__name__ == "ShowHandle":
                    value.close()
    assert (tmp_path / "shot.png").exists()
