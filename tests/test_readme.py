"""The README states what the code does: its first two commands are the set-up (the second is
what .ci/run runs), its key table is the keymap's keys, every `python -m viewer` line of it and
of docs/commands.md parses with the command line's own parser, and its links lead to files.
(Its Python section runs as written: tests/test_python_docs.py.) Nothing here opens a context."""

from __future__ import annotations

import os
import re
import shlex

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FENCE = re.compile(r"```(\w*)\n(.*?)```", re.S)


def read(name: str) -> str:
    with open(os.path.join(ROOT, name), encoding="utf-8") as fh:
        return fh.read()


def test_the_readme_starts_with_the_two_set_up_commands_and_ci_runs_the_second():
    language, first_block = FENCE.search(read("README.md")).groups()
    commands = [line.split("  #")[0].strip() for line in first_block.splitlines() if line.strip()]
    assert language == "sh" and commands == [
        "sh scripts/setup.sh && .venv/bin/python -m viewer",
        "sh scripts/setup.sh --test && .venv/bin/python -m pytest -q",
    ]
    ci = [line.strip() for line in read(".ci/run").splitlines()]
    setup, test = (part.strip() for part in commands[1].split("&&"))
    assert setup in ci and test in ci and ci.index(setup) < ci.index(test)


def test_the_key_table_lists_the_keymaps_keys():
    """Every key the viewer binds is in the README's table, and the table names no other."""
    from viewer.app.input.keymap import KEYMAP

    bound = {key for b in KEYMAP if b.keys for key in b.label.split(" / ")}
    table = read("README.md").split("| key | does |", 1)[1].split("\n\n", 1)[0]
    listed = set()
    for row in table.splitlines()[2:]:
        keys = row.split("|")[1].strip()
        listed |= {key.strip() for key in re.split(r",|;| or ", keys)}
    assert listed == bound


def command_lines(name: str) -> list[str]:
    """The `python -m viewer ...` lines of the file's sh blocks, continuations joined."""
    lines = []
    for language, block in FENCE.findall(read(name)):
        if language != "sh":
            continue
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split(" # ")[0].split("  #")[0]
            for part in line.split("&&"):
                if "-m viewer" in part:
                    lines.append(part.strip())
    return lines


@pytest.mark.parametrize("name", ["README.md", "docs/commands.md", "docs/install.md"])
def test_every_command_shown_parses(name):
    from viewer.cli import build_parser

    lines = command_lines(name)
    assert lines, name
    for line in lines:
        argv = shlex.split(line.split("-m viewer", 1)[1])
        args = build_parser().parse_args(argv)  # a ViewerError names the option on a bad line
        assert args.command in (None, "view", "render", "shaders", "sweep", "export", "bench"), line


@pytest.mark.parametrize("name", ["README.md", "docs/commands.md", "docs/install.md"])
def test_links_lead_to_files(name):
    folder = os.path.dirname(os.path.join(ROOT, name))
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", read(name))
    assert targets
    missing = [t for t in targets if not t.startswith("http") and not os.path.exists(os.path.join(folder, t))]
    assert not missing, missing
