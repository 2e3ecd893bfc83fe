"""The project speaks of itself: no source file, document, data file or report text refers to
documents a user does not have (the project brief and style guide of its development, by their
upper-case names) or to the numbers of tracker issues.  Conventions are cited from the project's
own docs instead ("docs/conventions.md, errata")."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# the words, spelled so that this file does not contain them
BRIEF, GUIDE = "S" + "PEC", "S" + "TYLE"
FORBIDDEN = [
    (re.compile(rf"\b{BRIEF}\b"), f"the {BRIEF} document"),
    (re.compile(rf"\b{BRIEF}\.md\b", re.I), f"the {BRIEF}.md file"),
    (re.compile(rf"\b{GUIDE}\b"), f"the {GUIDE} document"),
    (re.compile(r"\b[Ii]ssues?\s*#?\d+"), "an issue number"),
    (re.compile(r"\b[Ii]ssue's\b"), "an issue"),
]

# Legitimate code words: the sweep command's argument is a sweep *spec* file, shown in upper case
# as typer shows an argument, and the sweep tests name their spec text so.
CODE_WORDS = [
    re.compile(rf"the sweep {BRIEF} into OUT"),
    re.compile(rf'param_hint="{BRIEF}"'),
    re.compile(rf"^{BRIEF} = \"\"\"", re.M),
    re.compile(rf"\b{BRIEF}\.replace\("),
    re.compile(rf"write_text\({BRIEF}\)"),
    re.compile(rf"== {BRIEF}\b"),
]

# Files allowed to name those documents: none.
ALLOW_LIST: tuple[str, ...] = ()

TEXT_SUFFIXES = {".py", ".toml", ".csv", ".md", ".txt", ".j2", ".cfg", ".ini", ".yml", ".yaml", ".json", ".sh", ""}
SKIP_DIRS = {"__pycache__", ".git", ".pytest_cache", "build", "dist", "node_modules"}


def _files():
    for top in ("src", "docs", "tests", "benchmarks", ".ci"):
        for p in sorted((ROOT / top).rglob("*")):
            rel = p.relative_to(ROOT)
            if not p.is_file() or any(part in SKIP_DIRS or part.endswith(".egg-info") for part in rel.parts):
                continue
            if p.suffix in TEXT_SUFFIXES:
                yield p
    for name in ("README.md", "pyproject.toml"):
        if (ROOT / name).exists():
            yield ROOT / name


def offences(text: str) -> list[str]:
    """What ``text`` names that a user does not have (after removing the code words)."""
    for cw in CODE_WORDS:
        text = cw.sub("", text)
    out = []
    for pat, what in FORBIDDEN:
        for m in pat.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            out.append(f"line {line}: {what} ({m.group(0)!r})")
    return out


def test_no_file_names_documents_a_user_does_not_have():
    bad, allowed = {}, {}
    for p in _files():
        try:
            text = p.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        found = offences(text)
        if not found:
            continue
        rel = p.relative_to(ROOT).as_posix()
        (allowed if rel.startswith(ALLOW_LIST) else bad)[rel] = found
    if allowed:
        warnings.warn(f"{len(allowed)} allow-listed file(s) still to clean: {', '.join(sorted(allowed))}", stacklevel=2)
    assert not bad, "\n".join(f"{f}: {'; '.join(v[:3])}" for f, v in sorted(bad.items()))


def test_the_conventions_are_documented_with_anchors():
    text = (ROOT / "docs" / "conventions.md").read_text(encoding="utf-8")
    for anchor in ("timing", "units", "undershoot", "efficiency", "psd", "errata", "bypass-input", "columns"):
        assert f'<a id="{anchor}"></a>' in text, anchor
    cited = set()
    for p in _files():
        if p.suffix in (".py", ".toml", ".csv", ".md"):
            cited |= set(
                re.findall(
                    r"docs/conventions\.md, ([a-z][a-z -]*[a-z])", p.read_text(encoding="utf-8", errors="ignore")
                )
            )
    sections = {m.lower() for m in re.findall(r"^## (.+)$", text, re.M)}
    assert cited and cited <= sections, sorted(cited - sections)


def test_the_generated_report_names_no_such_document(report_html):
    text = report_html.read_text(encoding="utf-8")
    text = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", text)
    assert offences(text) == []
    assert "docs/conventions.md" in text
