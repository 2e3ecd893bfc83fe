"""The code blocks of README.md and of the site's pages run as written.

Each file's ```python blocks run one after the other in one namespace, in a temporary
folder (they write files there).  Shell blocks are not run (some take minutes: the whole
campaign); instead each ``hydrorig COMMAND`` they show must be a command of the CLI.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FILES = [
    "README.md",
    "docs/getting-started.md",
    "docs/parameters.md",
    "docs/scenarios.md",
    "docs/controllers.md",
    "docs/exports.md",
]
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def blocks(path: Path, lang: str) -> list[str]:
    return [code for kind, code in BLOCK.findall(path.read_text(encoding="utf-8")) if kind == lang]


def test_readme_and_getting_started_have_python_blocks():
    assert blocks(ROOT / "README.md", "python")
    assert len(blocks(ROOT / "docs/getting-started.md", "python")) >= 2


@pytest.mark.parametrize("name", FILES)
def test_python_blocks_run_as_written(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    ns: dict = {"__name__": "__docs__"}
    for i, code in enumerate(blocks(ROOT / name, "python")):
        try:
            exec(compile(code, f"{name}, python block {i + 1}", "exec"), ns)
        except Exception as exc:  # pragma: no cover - the message is the point
            pytest.fail(f"{name}, python block {i + 1} failed: {type(exc).__name__}: {exc}\n{code}")
    import matplotlib.pyplot as plt

    plt.close("all")


def _cli_commands() -> dict[str, set[str]]:
    import typer.main

    from hydrorig.cli.main import app

    group = typer.main.get_command(app)
    out: dict[str, set[str]] = {}
    for name, cmd in group.commands.items():  # type: ignore[attr-defined]
        out[name] = set(getattr(cmd, "commands", {}) or {})
    return out


@pytest.mark.parametrize("name", FILES)
def test_shell_blocks_name_existing_commands(name):
    commands = _cli_commands()
    for code in blocks(ROOT / name, "bash"):
        for line in code.splitlines():
            for part in re.split(r"&&|\|", line.split("#", 1)[0]):
                words = shlex.split(part.strip()) if part.strip() else []
                if not words or words[0] != "hydrorig" or len(words) < 2:
                    continue
                assert words[1] in commands, f"{name}: {line.strip()!r}: no command {words[1]!r}"
                sub = commands[words[1]]
                if sub and len(words) > 2 and not words[2].startswith("-"):
                    assert words[2] in sub, f"{name}: {line.strip()!r}: no command {words[1]} {words[2]!r}"
