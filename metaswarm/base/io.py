"""File helpers: atomic writes, reading TOML/JSON with clear errors, output directories and their lock."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import sys
import tempfile
import tomllib
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from metaswarm.base.errors import ConfigError, LimitError, OutputError, shorten
from metaswarm.base.limits import MAX_DEPTH, format_bytes, max_input_bytes
from metaswarm.base.validation import check_plain_data


def _write_atomic(path: Path, data: bytes, durable: bool) -> None:
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"{shorten(path)}: cannot write ({exc.strerror or exc})") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes 0600; give the file ordinary permissions
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, path)  # replaces a symlink at ``path`` itself: never writes through it
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise OutputError(f"{shorten(path)}: cannot write ({exc.strerror or exc}); nothing was left there") from None
        raise


def check_writable(path: Path, what: str) -> None:
    """Fail before any work if the file ``path`` could not be written where :func:`write_text_atomic`
    writes it (its folder created as that would create it, a temporary file written and removed);
    ``what`` names the option in the message (``"--checkpoint"``)."""
    path = Path(path)
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{what} {shorten(path)}: cannot write there: {shorten(ancestor)} is a file, not a folder")
    created = [d for d in (path.parent, *path.parent.parents) if d not in (ancestor, *ancestor.parents)]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise OutputError(f"{what} {shorten(path)}: cannot write there ({exc.strerror or exc})") from None
    finally:
        for folder in created:  # deepest first; the write itself makes them again
            try:
                folder.rmdir()
            except OSError:
                pass


def write_text_atomic(path: Path, text: str, *, durable: bool = True) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the whole new one, never a part.

    A temporary file in the same folder is written (and, if ``durable``, fsynced), then renamed
    over ``path``. A failure (full disk, file-size limit, a directory in the way) removes the
    temporary file and raises :class:`~metaswarm.base.errors.OutputError` naming ``path``.
    """
    _write_atomic(path, text.encode("utf-8"), durable)


def write_bytes_atomic(path: Path, data: bytes, *, durable: bool = True) -> None:
    """:func:`write_text_atomic` for bytes (figures, animations)."""
    _write_atomic(path, bytes(data), durable)


#: Longest folder or file name made from a label; longer labels keep their start and a hash.
MAX_SLUG = 80


def slug(label: str) -> str:
    """The folder/file name of a label: runs of other characters become ``-``; at most ``MAX_SLUG`` long."""
    s = re.sub(r"[^A-Za-z0-9._-]+", "-", label).strip("-.") or "x"
    if len(s) > MAX_SLUG:
        s = s[: MAX_SLUG - 17].rstrip("-.") + "-" + hashlib.sha256(label.encode("utf-8")).hexdigest()[:16]
    return s


def write_labelled_json(out_dir: Path, records: dict[str, Any], stem: str) -> list[Path]:
    """Write one JSON file per labelled record, atomically: ``<stem>.json`` for a single record,
    ``<stem>-<slug of label>.json`` for several (the files a plugin's solution report writes)."""
    out_dir = Path(out_dir)
    single = len(records) == 1
    written = []
    for label, record in records.items():
        target = out_dir / (f"{stem}.json" if single else f"{stem}-{slug(label)}.json")
        write_text_atomic(target, json.dumps(record, indent=1))
        written.append(target)
    return written


@functools.lru_cache(maxsize=1)
def _syncfs():
    """``syncfs(2)`` from the C library where there is one (Linux), else None."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.syncfs
    except (OSError, AttributeError):
        return None


def sync_files(paths: Iterable[Path]) -> None:
    """Make files written with ``durable=False`` (and their folders' entries) durable.

    One ``syncfs`` of their file system where available (one flush for any number of files),
    else an ``fsync`` of each file and folder.
    """
    paths = [Path(p) for p in paths]
    if not paths:
        return
    syncfs = _syncfs()
    folders = {p.parent for p in paths}
    if syncfs is not None:
        fd = os.open(next(iter(folders)), os.O_RDONLY)
        try:
            if syncfs(fd) == 0:
                return
        finally:
            os.close(fd)
    for p in [*paths, *folders]:
        try:
            fd = os.open(p, os.O_RDONLY)
        except FileNotFoundError:
            continue
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def read_limited(path: Path) -> bytes:
    """The bytes of ``path``, refused (without reading on) past ``METASWARM_MAX_INPUT_MB``."""
    cap = max_input_bytes()
    with open(path, "rb") as fh:
        raw = fh.read(cap + 1)
    if len(raw) > cap:
        raise LimitError(f"{shorten(path)}: larger than the {format_bytes(cap)} limit of input files; "
                         f"set METASWARM_MAX_INPUT_MB to allow more")
    return raw


def read_mapping(path: str | Path) -> dict[str, Any]:
    """Read a TOML (``.toml``) or JSON file into a dict; a :class:`ConfigError` names what is wrong."""
    path = Path(path)
    where = shorten(path)
    try:
        raw = read_limited(path)
    except FileNotFoundError:
        raise ConfigError(f"{where}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{where}: is a directory, not a file") from None
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{where}: not a UTF-8 text file") from None
    toml = path.suffix.lower() == ".toml"
    try:
        data = tomllib.loads(text) if toml else json.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: invalid TOML: {shorten(exc)}") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{where}: invalid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise ConfigError(f"{where}: nested too deeply (more than {MAX_DEPTH} levels are refused)") from None
    except ValueError as exc:  # an integer of more digits than Python converts
        limit = sys.get_int_max_str_digits()
        if "limit" in str(exc) and limit:
            raise ConfigError(f"{where}: a number of more than {limit:,} digits is refused") from None
        raise ConfigError(f"{where}: cannot read a number: {shorten(exc)}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a table/object at the top level, found {type(data).__name__}")
    check_plain_data(data, where)
    return data


def out_dir_argument(text: str) -> Path:
    """``argparse`` type of ``--out``: a non-empty path (``--out ''`` would silently mean ``.``)."""
    import argparse

    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty: give a directory, e.g. --out results/run1")
    return Path(text)


def prepare_out_dir(out: Path, *, files: Iterable[str] = (), dirs: Iterable[str] = ()) -> None:
    """Make ``out`` and check it takes files, before any work; a :class:`ConfigError` says why not.

    ``files`` are the names the command will write there (each must not be a directory);
    ``dirs`` are folders it will write into (each must be a real folder or absent: not a file,
    not a symbolic link).
    """
    out = Path(out)
    where = f"--out {shorten(out)}"
    try:
        if out.exists() and not out.is_dir():
            raise ConfigError(f"{where}: exists and is not a directory")
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".metaswarm-write-test"
        probe.write_text("")
        probe.unlink()
        for name in files:
            if (out / name).is_dir():
                raise ConfigError(f"{where}: {shorten(name)} is a directory; the command writes a file of that name")
        for name in dirs:
            if (out / name).is_symlink():
                raise ConfigError(f"{where}: {shorten(name)} is a symbolic link; the command writes a folder of that "
                                  f"name and does not follow links")
            if (out / name).exists() and not (out / name).is_dir():
                raise ConfigError(f"{where}: {shorten(name)} is a file; the command writes a folder of that name")
    except OSError as exc:
        raise ConfigError(f"{where}: cannot write there ({exc.strerror or exc})") from None


def check_no_links(out: Path, path: Path) -> None:
    """Refuse ``path`` (inside the output directory ``out``) if ``path`` or a folder between
    ``out`` and it is a symbolic link: nothing a command writes or reads under ``--out``
    follows a link planted there. A :class:`ConfigError` names the link."""
    out, path = Path(out), Path(path)
    try:
        parts = path.relative_to(out).parts
    except ValueError:
        raise ConfigError(f"--out {shorten(out)}: {shorten(path)} is not inside it") from None
    current = out
    for part in parts:
        if part in ("", ".", ".."):
            raise ConfigError(f"--out {shorten(out)}: {shorten(path)}: '..' is not a folder of it")
        current = current / part
        if current.is_symlink():
            raise ConfigError(f"--out {shorten(out)}: {shorten(current)} is a symbolic link; metaswarm does not follow "
                              f"links inside an output directory (remove it, or choose another directory)")


LOCK_NAME = ".metaswarm.lock"


@contextmanager
def out_dir_lock(out: Path) -> Iterator[None]:
    """Hold the lock of an output directory; a second process is refused at once, naming the first.

    The lock (``flock`` on ``out/.metaswarm.lock``) is released when the process ends, however
    it ends, so a killed run never leaves a stale lock behind.
    """
    import fcntl

    out = Path(out)
    path = out / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise ConfigError(f"--out {shorten(out)}: cannot create its lock file ({exc.strerror or exc})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "unknown"
            raise ConfigError(f"--out {shorten(out)}: in use by another metaswarm process (pid {holder}); wait for "
                              f"it to finish or choose another directory") from None
        except OSError:
            pass  # a file system without locks: go on unlocked, as before
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode("ascii"), 0)
        yield
    finally:
        os.close(fd)
