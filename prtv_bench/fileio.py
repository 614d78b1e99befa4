"""Atomic file output: temporary file in the same folder, fsync, rename.

Readers (and a resumed batch after a crash) see the old file or the new one, never a
half-written one. Files get the permissions an ordinary ``open`` would give them
(``mkstemp`` alone makes them 0600).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def _ordinary_permissions(tmp: str) -> None:
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]):
    """Yield a temporary path next to ``path``; on success it is renamed over ``path``.

    For writers that want a file name (``DataFrame.to_parquet``, ``Figure.savefig``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}",
                               dir=path.parent)
    os.close(fd)
    try:
        _ordinary_permissions(tmp)
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


#: the files of a results folder that no output option may overwrite (the durable record,
#: the tables rebuilt from it, the batch's description; figures and Table I files are
#: redrawn by every run) and its folders of plan files and state: the names of
#: :mod:`prtv_bench.results.layout` (a test holds them equal; not imported from there, so
#: that `plan` and `simulate` do not load the results package)
RESULTS_OWN_FILES = ("runs.jsonl", "runs.parquet", "runs.csv", "meta.json")
RESULTS_OWN_DIRS = ("plans", ".prtv-bench")
#: what makes a folder a results folder
RESULTS_MARKERS = ("runs.jsonl", "meta.json", ".prtv-bench")


def protected_results_file(path: str | os.PathLike[str]) -> Path | None:
    """The results folder that ``path`` would write into as one of its own files (one of
    :data:`RESULTS_OWN_FILES`, or anything in its ``plans/`` or ``.prtv-bench/``), or
    None. A folder is a results folder when it holds ``runs.jsonl``, ``meta.json`` or
    ``.prtv-bench/``."""
    target = Path(path).resolve()

    def is_results(folder: Path) -> bool:
        return any((folder / name).exists() for name in RESULTS_MARKERS)

    if target.name in RESULTS_OWN_FILES and is_results(target.parent):
        return target.parent
    for parent in target.parents:
        if parent.name in RESULTS_OWN_DIRS and is_results(parent.parent):
            return parent.parent
    return None


def refuse_results_file(path: str | os.PathLike[str]) -> None:
    """InputError when ``path`` is a file a results folder keeps for itself (its
    ``runs.jsonl``, ``runs.parquet``, ``runs.csv``, ``meta.json``, or a file in its
    ``plans/`` or ``.prtv-bench/``): an output option pointed there would overwrite the
    runs (``table X --output X/runs.jsonl``)."""
    from prtv_bench.errors import InputError

    folder = protected_results_file(path)
    if folder is not None:
        raise InputError(f"is a file the results folder {folder} keeps (its runs, meta or "
                         "plans); write the output elsewhere", file=str(path))


def check_figure_file(path: str | os.PathLike[str], *, animated: bool = False,
                      only: tuple[str, ...] | None = None) -> Path:
    """:func:`check_output_file`, and that the file's extension is a format the figure
    can be written in: one matplotlib saves (``--plot``), or for an animation one Pillow
    writes with several frames (``--animate``: gif, png, webp, ...); ``only``: the
    extensions the command writes (``show --plot`` draws PNG). Checked before the work, so
    an ``out.txt`` is not found out after a whole simulation."""
    from prtv_bench.errors import InputError

    target = check_output_file(path)
    ext = target.suffix.lower()
    if animated:
        from PIL import Image

        known = sorted(e for e, f in Image.registered_extensions().items()
                       if f in Image.SAVE_ALL)
    else:
        from matplotlib.backend_bases import FigureCanvasBase

        known = sorted("." + e for e in FigureCanvasBase.get_supported_filetypes()
                       if e != "pgf")           # needs LaTeX: it would fail after the work
    if only is not None:
        known = [e for e in known if e in only]
    if ext not in known:
        what = "an animation" if animated else "a figure"
        raise InputError(f"cannot write {what} as {ext or 'a file without an extension'} "
                         f"(formats: {' '.join(e.lstrip('.') for e in known)})",
                         file=str(path))
    return target


def check_output_file(path: str | os.PathLike[str]) -> Path:
    """Prove ``path`` can be written before any long work: its folder exists (or can be
    made) and takes a file, and ``path`` is not a folder. Raises
    :class:`~prtv_bench.errors.InputError` naming the path (exit code 2 on the command
    line); the probe file is removed again."""
    from prtv_bench.errors import InputError

    target = Path(path)
    if target.is_dir():
        raise InputError("is a folder, not a file", file=str(path))
    refuse_results_file(path)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise InputError(f"cannot write here: {err.strerror or err}", file=str(path)) from None
    return target
