"""What a procedure is: its keys, its runner, its plan and its extra check."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..spec import Field

__all__ = ["Procedure"]


@dataclass(frozen=True)
class Procedure:
    """A procedure: its keys, its runner ``run(ctx)``, the number of progress steps it
    takes (``plan(exp)``) and an optional extra check of a loaded file (``validate(exp)``)."""

    name: str
    fields: dict[str, Field]
    run: Callable
    plan: Callable
    validate: Callable | None = None
    doc: str = field(default="", compare=False)
