"""Atomic file output: a file is either complete or absent, never half written.

Every writer goes through :func:`atomic_path`: the data goes to a temporary file next to
the destination (``.<name>.tmp-XXXXXXXX<suffix>``), which is renamed onto it only once
complete. The destination is resolved first, so a symlink is written *through* (its
target is replaced, the link stays), and anything at the path that is not a regular
file (a folder, a device such as ``/dev/null``, a FIFO) is refused rather than replaced.
Every filesystem failure (read-only folder, disk full, a file where a folder is
expected, a name too long, ...) raises :class:`~flutter_env.errors.OutputError` with a
one-line message naming the path; the temporary file is removed. A process killed
mid-write (``kill -9``) can leave a temporary file behind: :func:`remove_orphans` deletes
them (``train.py`` does so in the run folder it holds the lock of).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from flutter_env.errors import OutputError
from flutter_env.strict_json import dumps

TMP_MARK = ".tmp-"


def output_error(path: str | Path, exc: OSError) -> OutputError:
    """One-line error for a failed write of ``path``."""
    why = exc.strerror or type(exc).__name__
    where = exc.filename if exc.filename not in (None, str(path)) else None
    if where is not None and TMP_MARK in str(where):
        where = None
    return OutputError(f"cannot write '{path}': {why}" + (f" ({where})" if where else ""))


def resolve_output(path: str | Path) -> Path:
    """The file a write of ``path`` replaces: symlinks followed, non-regular files refused."""
    dest = Path(os.path.realpath(path))
    try:
        st = os.stat(dest)
    except FileNotFoundError:
        return dest
    except OSError as exc:
        raise output_error(path, exc) from exc
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise OutputError(f"cannot write '{path}': it is {kind} (give the path of a file to write)")
    return dest


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success."""
    dest = resolve_output(path)
    tmp = None
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.name}{TMP_MARK}",
                                   suffix=suffix or dest.suffix)
        os.close(fd)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files; results are meant to be shared
        yield Path(tmp)
        os.replace(tmp, dest)
        tmp = None
    except OSError as exc:
        raise output_error(path, exc) from exc
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def write_json(path: str | Path, data: Any) -> None:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(dumps(data, indent=2) + "\n")


def write_text(path: str | Path, text: str) -> None:
    """Write text atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def atomic_savez(path: str | Path, **arrays: Any) -> Path:
    """``numpy.savez`` to ``path`` atomically (temp file in the same folder, fsync, rename)."""
    import numpy as np

    with atomic_path(path, suffix=".tmp") as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)


def remove_orphans(folder: str | Path) -> list[Path]:
    """Delete the temporary files of interrupted atomic writes in ``folder``; return them.

    Only call this on a folder no other process is writing to (e.g. under a lock).
    """
    out = []
    for p in Path(folder).glob(f".*{TMP_MARK}*"):
        if p.is_file() and not p.is_symlink():
            with contextlib.suppress(OSError):
                p.unlink()
                out.append(p)
    return out


def check_writable(path: str | Path, folder: bool = False) -> None:
    """Fail now (OutputError) rather than after a long computation if ``path`` cannot be written.

    ``folder``: ``path`` is an output folder (created), else a file (its folder is created).
    """
    target = Path(path) if folder else resolve_output(path)
    where = target if folder else target.parent
    try:
        if folder and target.exists() and not target.is_dir():
            raise OutputError(f"cannot write into '{path}': it is not a folder")
        where.mkdir(parents=True, exist_ok=True)
        name = "x" if folder else target.name
        fd, tmp = tempfile.mkstemp(dir=where, prefix=f".{name}{TMP_MARK}")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise output_error(path, exc) from exc
