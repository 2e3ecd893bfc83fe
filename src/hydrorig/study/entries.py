"""The study's entries as data (``study/data/architectures.toml``) and the circuits they name.

An entry is a name -> a circuit definition (``hydrorig/circuit/data/<circuit>.toml``), the
scenario or parameter overrides that make it, what it is, its stated settings and, for the
valve-controlled circuits, the column of the thesis's Table 1.1 it stands for.  Any circuit
that takes a speed command may also be named directly (an entry of its own name, no
overrides), so circuits added later join the study without an edit here.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..engine.protocols import CIRCUIT_PROTOCOL
from ..params import ParameterError

__all__ = [
    "Entry",
    "StudyError",
    "load_entries",
    "circuit_available",
    "speed_circuits",
    "resolve",
    "ENTRIES_FILE",
]

#: the shipped entries file
ENTRIES_FILE = "architectures.toml"


class StudyError(ParameterError):
    """A study input that cannot be used (the file or option, the key, what is allowed)."""


@dataclass(frozen=True)
class Entry:
    """One architecture on the task: ``circuit`` with ``overrides`` (dotted keys, units allowed)."""

    name: str
    circuit: str
    label: str = ""
    what: str = ""
    overrides: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, str] = field(default_factory=dict)
    table_1_1: Mapping[str, str] = field(default_factory=dict)  # column, efficiency (published)
    pump_control: bool = False  # the thesis's argument: pump control beats every Table 1.1 circuit

    @property
    def title(self) -> str:
        """What tables and figures call the entry: its label, or its name."""
        return self.label or self.name


def _circuit_dir() -> Path:
    return Path(str(resources.files("hydrorig.circuit").joinpath("data")))


def circuit_available(name: str) -> bool:
    """True when the definition file of the circuit ``name`` exists now (read at every call:
    circuits that are added while a session runs count)."""
    return (_circuit_dir() / f"{name}.toml").is_file()


def speed_circuits() -> list[str]:
    """The circuit definitions there are now that take a speed command (not the benches)."""
    return sorted(p.stem for p in _circuit_dir().glob("*.toml") if p.is_file() and p.stem not in CIRCUIT_PROTOCOL)


def load_entries(path: str | Path | None = None) -> dict[str, Entry]:
    """The entries of ``path`` (default: the shipped ``architectures.toml``), in file order."""
    if path is None:
        text = resources.files("hydrorig.study").joinpath("data", ENTRIES_FILE).read_text(encoding="utf-8")
        where = ENTRIES_FILE
    else:
        p = Path(path)
        where = p.name
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise StudyError(
                str(p), "-", f"cannot read the file: {exc.strerror or exc}", "an entries TOML file"
            ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(where, "-", f"not valid TOML: {exc}", "an entries TOML file") from None
    allowed = {"circuit", "label", "what", "overrides", "settings", "table_1_1", "pump_control"}
    out: dict[str, Entry] = {}
    for name, tab in dict(data.get("entries", {})).items():
        if not isinstance(tab, Mapping) or "circuit" not in tab:
            raise StudyError(
                where, f"entries.{name}", "an entry needs a circuit", "circuit = 'full', overrides = {...}"
            )
        bad = sorted(set(tab) - allowed)
        if bad:
            raise StudyError(where, f"entries.{name}.{bad[0]}", "unknown key", ", ".join(sorted(allowed)))
        out[name] = Entry(
            name=name,
            circuit=str(tab["circuit"]),
            label=str(tab.get("label", "")),
            what=str(tab.get("what", "")),
            overrides=dict(tab.get("overrides", {})),
            settings={str(k): str(v) for k, v in dict(tab.get("settings", {})).items()},
            table_1_1={str(k): str(v) for k, v in dict(tab.get("table_1_1", {})).items()},
            pump_control=bool(tab.get("pump_control", False)),
        )
    if not out:
        raise StudyError(where, "entries", "no entries", "[entries.NAME] tables")
    return out


def allowed_names(entries: Mapping[str, Entry]) -> list[str]:
    """What ``--circuits`` accepts: the names of ``entries``, then the speed circuits that are not an entry's name."""
    return list(entries) + [c for c in speed_circuits() if c not in entries]


def resolve(names: Sequence[str] | None, entries: Mapping[str, Entry], option: str = "--circuits") -> list[Entry]:
    """The entries ``names`` asks for (entry names or plain circuit names; None or empty: every
    entry of ``entries``); a name that is neither raises :class:`StudyError` naming the allowed
    ones, with ``option`` (the command-line option) as where it came from."""
    if not names:
        return list(entries.values())
    circuits = set(speed_circuits())
    out: list[Entry] = []
    for n in names:
        n = n.strip()
        if not n:
            continue
        if n in entries:
            out.append(entries[n])
        elif n in circuits:
            out.append(Entry(name=n, circuit=n, label=n, what=f"the circuit {n!r} as its file defines it"))
        else:
            raise StudyError(
                option,
                n,
                "not an entry of the study nor a circuit that takes a speed command",
                "entries: " + ", ".join(entries) + "; or a circuit: " + ", ".join(sorted(circuits - set(entries))),
            )
    if not out:
        raise StudyError(option, "-", "no entry named", "entries: " + ", ".join(entries))
    return list({e.name: e for e in out}.values())
