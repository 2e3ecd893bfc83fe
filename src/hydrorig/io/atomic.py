"""Write to a temporary name in the same folder, then rename: a failed write never leaves a
half file and never damages a result already there.

The temporary file is ``.NAME.PID.XXXXXXXX.tmp`` beside ``NAME`` (``PID`` the writing
process).  A process killed while writing leaves it behind; :func:`remove_stale_temps`
removes those whose process is gone (and the ``.NAME.XXXXXXXX.tmp`` of earlier versions),
never one a live process is still writing.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_text", "remove_stale_temps", "is_temp_name"]

# .NAME.PID.XXXXXXXX.tmp (PID optional: the names of earlier versions); XXXXXXXX is mkstemp's
_TEMP = re.compile(r"^\.(?P<name>.+?)\.(?:(?P<pid>\d+)\.)?[a-z0-9_]{8}\.tmp$")


def is_temp_name(name: str, target: str | None = None) -> bool:
    """Whether ``name`` is an atomic writer's temporary file (of ``target``'s, if given)."""
    m = _TEMP.match(name)
    if m is None:
        return False
    return target is None or name.startswith(f".{target}.")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def _stale(name: str) -> bool:
    m = _TEMP.match(name)
    if m is None:
        return False
    return m.group("pid") is None or not _alive(int(m.group("pid")))


def remove_stale_temps(folder: str | Path, target: str | None = None, recursive: bool = False) -> list[Path]:
    """Remove the temporary files left in ``folder`` by killed writers (only ``target``'s when
    given; in the subfolders too with ``recursive``); returns what was removed."""
    folder = Path(folder)
    removed: list[Path] = []
    if not folder.is_dir():
        return removed
    walk = os.walk(folder) if recursive else [(str(folder), [], os.listdir(folder))]
    for root, _dirs, files in walk:
        for name in files:
            if is_temp_name(name, target) and _stale(name):
                p = Path(root) / name
                try:
                    if p.is_file():
                        p.unlink()
                        removed.append(p)
                except OSError:
                    pass
    return removed


def _missing_parents(path: Path) -> list[Path]:
    """The folders above ``path`` that do not exist yet, outermost first."""
    out = []
    p = path.parent
    while not p.exists() and p != p.parent:
        out.append(p)
        p = p.parent
    return out[::-1]


def _about(filename: str | bytes | None, path: Path) -> bool:
    """Whether an error's ``filename`` is the write of ``path``: none given, the temporary
    file, or a folder above ``path``."""
    if filename is None:
        return True
    f = Path(os.fsdecode(filename))
    return f.name.startswith(f".{path.name}.") or f in path.parents


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only if the block succeeds.

    On failure (an exception, Ctrl-C) the temporary file is removed, and so are the folders
    this call created for it; an ``OSError`` of the write (a full disk, no permission) is
    raised again naming ``path``, not the temporary file.
    """
    path = Path(path)
    created = _missing_parents(path)
    tmp_path: Path | None = None
    try:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
            os.close(fd)
            tmp_path = Path(tmp)
            yield tmp_path
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the file normal permissions
            os.replace(tmp_path, path)
        except OSError as exc:
            if exc.errno is not None and _about(exc.filename, path):
                raise OSError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path)) from exc
            raise
    except BaseException:
        if tmp_path is not None and tmp_path.exists():
            tmp_path.unlink()
        for d in reversed(created):
            try:
                d.rmdir()
            except OSError:
                break
        raise
    finally:
        if tmp_path is not None and tmp_path.exists():
            tmp_path.unlink()


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
