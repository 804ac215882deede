"""Output folders a user can trust: claimed before the work, written whole or not at all.

The rules (``docs/reliability.md``):

- **Claimed first.** :func:`claim_output_dir` checks the folder, creates its parent and
  takes a lock beside it (``.NAME.intervalsysid-lock``, an ``flock``) before any
  computation, so a second run into the same folder is refused at once instead of racing
  the first.  A lock left by a killed run holds no ``flock`` and is taken over.
- **Only our own folders are replaced.** An existing folder is written over only when it is
  empty, or when it holds an earlier result of this tool (its manifest ``.intervalsysid``
  lists every file in it) *and* ``force`` is given.  A folder with any other file, one that
  holds an input of the run, the current folder or one of its ancestors, a mount point and
  a dangling symbolic link are refused with a message that says what is there.  A symbolic
  link to a folder is followed: the results go where it points and the link stays.
- **Atomic.** Everything is written into a temporary folder beside the target
  (``.NAME.partial-*``) and swapped in with one ``renameat2(RENAME_EXCHANGE)`` where the
  platform has it (Linux), so that at every instant the target holds either the old or the
  new result; elsewhere the two-step rename of version 0.1 is kept.  A failure, Ctrl-C,
  SIGTERM or SIGHUP removes the temporary folder; a run killed outright leaves it marked
  as partial, and the next run into the same folder removes it.
- **Names from files never become paths unsanitised**: :func:`safe_stem`.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import json
import os
import re
import shutil
import stat
import sys
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .errors import InputError

__all__ = [
    "MANIFEST",
    "OutputFolder",
    "atomic_output_dir",
    "check_output_dir",
    "claim_output_dir",
    "dumps_json",
    "safe_stem",
    "write_json",
    "write_text_atomic",
]

MANIFEST = ".intervalsysid"
"""The file in every folder this tool wrote: which files it wrote (JSON)."""

# Errors of the file system a user can act on (space, permissions, limits), not bugs.
_ENVIRONMENT_ERRNOS = {
    errno.ENOSPC,
    errno.EDQUOT,
    errno.EROFS,
    errno.EACCES,
    errno.EPERM,
    errno.EFBIG,
    errno.ENAMETOOLONG,
    errno.EIO,
    errno.ENOTDIR,
    errno.EEXIST,
    errno.ENOTEMPTY,
    errno.EXDEV,
    errno.EBUSY,
    errno.ELOOP,
}

_NAME_MAX = 255
"""Longest file name (bytes) on the file systems in use (ext4, xfs, btrfs, APFS, NTFS)."""

# What version 0.1 wrote (it had no manifest): such a folder still counts as a result.
_LEGACY_NAMES = re.compile(
    r"^(result\.json|analysis\.json|settings\.toml|report\.html|model\.mat|data\.csv|"
    r"spectra\.npz|[\w.-]+\.(png|svg))$"
)


def safe_stem(name: str, taken: Iterable[str] = ()) -> str:
    """A file-name stem for ``name`` (a family name, say) that cannot leave its folder.

    Only ASCII letters, digits, ``.``, ``_`` and ``-`` are kept (anything else becomes
    ``_``), a leading dot or dash is dropped (no hidden files, no option-like names), the
    length is capped at 64 characters, and a stem already in ``taken`` gets a suffix
    ``-2``, ``-3``, ...

    Examples
    --------
    >>> safe_stem("discrete_structure2")
    'discrete_structure2'
    >>> safe_stem("../../escaped"), safe_stem("/some/dir/victim.x"), safe_stem("")
    ('escaped', 'some_dir_victim.x', 'family')
    >>> safe_stem("plant $\\\\frac{a}{$ v2"), safe_stem("a/b", taken=["a_b"])
    ('plant_frac_a_v2', 'a_b-2')
    """
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name))
    stem = re.sub(r"_*\.{2,}_*", "_", stem)  # no '..' anywhere
    stem = stem.strip("._-")[:64].rstrip("._-") or "family"
    if stem.split(".")[0].upper() in {"CON", "PRN", "AUX", "NUL", "COM1", "LPT1"}:
        stem = f"_{stem}"  # reserved device names on Windows
    used = set(taken)
    out, k = stem, 1
    while out in used:
        k += 1
        out = f"{stem}-{k}"
    return out


# ---------------------------------------------------------------------------- checks
def _display(path: str | os.PathLike[str]) -> str:
    return os.fspath(path)


def _resolve_target(path: str | os.PathLike[str]) -> Path:
    """The absolute folder to write; a symbolic link to a folder is followed."""
    shown = _display(path)
    p = Path(path).expanduser()
    for part in p.parts:
        if len(os.fsencode(part)) > _NAME_MAX:
            raise InputError(
                f"--out '{shown}' has a name of {len(os.fsencode(part))} bytes, longer than "
                f"file systems allow ({_NAME_MAX}): choose a shorter --out"
            )
    if os.path.islink(p):
        real = Path(os.path.realpath(p))
        if not real.exists():
            raise InputError(
                f"--out '{shown}' is a symbolic link to '{os.readlink(p)}', which does not "
                "exist: create that folder, or choose another --out"
            )
        p = real
    else:
        # Resolve the parents (they may be links) but keep the last name as given.
        p = (
            Path(os.path.realpath(p.parent)) / p.name
            if p.name not in ("", ".", "..")
            else (Path(os.path.realpath(p)))
        )
    if p.exists() and not p.is_dir():
        raise InputError(f"output path '{shown}' is a file, not a folder: choose another --out")
    here = Path(os.path.realpath(os.getcwd()))
    if p == Path(p.anchor) or p == here or p in here.parents:
        raise InputError(
            f"--out '{shown}' is the current folder or one that holds it: a run replaces its "
            "output folder whole, so give a new folder, e.g. --out run1"
        )
    if p.is_dir() and os.path.ismount(p):
        raise InputError(
            f"--out '{shown}' is a mount point, which cannot be replaced by renaming: give a "
            f"folder inside it, e.g. --out {shown.rstrip('/')}/run1"
        )
    return p


def _entries(folder: Path) -> list[str]:
    try:
        return sorted(os.listdir(folder))
    except OSError as exc:
        raise InputError(f"cannot list the output folder '{folder}' ({exc.strerror})") from None


def _read_manifest(folder: Path) -> dict[str, Any] | None:
    p = folder / MANIFEST
    try:
        if not stat.S_ISREG(os.lstat(p).st_mode) or os.lstat(p).st_size > 1 << 20:
            return None
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(data, dict) or data.get("written_by") != "intervalsysid":
        return None
    return data


def _is_file(folder: Path, name: str) -> bool:
    try:
        mode = os.lstat(folder / name).st_mode
    except OSError:
        return False
    return stat.S_ISREG(mode) or stat.S_ISLNK(mode)


def _legacy_result(folder: Path, entries: list[str]) -> list[str] | None:
    """For a result folder of version 0.1 (no manifest, recognised by its record), the names
    0.1 never writes; None when the folder is not such a result."""
    for record in ("result.json", "analysis.json"):
        if record in entries and _is_file(folder, record):
            try:
                with open(folder / record, encoding="utf-8") as fh:
                    head = fh.read(4096)
            except (OSError, UnicodeDecodeError):
                return None
            if re.search(r'"schema":\s*"intervalsysid\.', head) is None:
                return None
            return [e for e in entries if not (_LEGACY_NAMES.match(e) and _is_file(folder, e))]
    return None


def _classify(folder: Path) -> tuple[str, list[str]]:
    """``("empty" | "result" | "partial" | "foreign", names not written by this tool)``."""
    entries = _entries(folder)
    if not entries:
        return "empty", []
    manifest = _read_manifest(folder)
    if manifest is not None and manifest.get("state") == "partial":
        return "partial", []
    if manifest is not None and isinstance(manifest.get("files"), list):
        listed = {str(f) for f in manifest["files"]} | {MANIFEST}
        foreign = [e for e in entries if e not in listed or not _is_file(folder, e)]
    else:
        legacy = _legacy_result(folder, entries)
        foreign = entries if legacy is None else legacy
    return ("result" if not foreign else "foreign"), foreign


def _names(names: list[str], limit: int = 5) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_output_dir(
    path: str | os.PathLike[str], force: bool, inputs: Iterable[str | os.PathLike[str]] = ()
) -> Path:
    """Refuse, before any work, an output folder that cannot or must not be written.

    Returns the absolute folder that will be written (a symbolic link followed).

    Raises
    ------
    InputError
        The path is a file, a dangling link, a mount point, the current folder or one of
        its ancestors; the folder holds an input of the run; it holds an earlier result
        and ``force`` is not given; it holds files this tool did not write (with or
        without ``force``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()).resolve() / "new"
    >>> check_output_dir(d, force=False) == d
    True
    >>> _ = (d.parent / "notes.txt").write_text("mine")
    >>> check_output_dir(d.parent, force=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: output folder '...' holds files that intervalsysid did ...
    """
    shown = _display(path)
    target = _resolve_target(path)
    for item in inputs:
        real = Path(os.path.realpath(item))
        if _inside(real, target):
            raise InputError(
                f"output folder '{shown}' holds the input '{_display(item)}': a run replaces "
                "its output folder whole, so write the results elsewhere (another --out)"
            )
    if not target.is_dir():
        return target
    kind, foreign = _classify(target)
    if kind == "foreign":
        raise InputError(
            f"output folder '{shown}' holds files that intervalsysid did not write "
            f"({_names(foreign)}): choose another --out (--force replaces only an earlier "
            "result of intervalsysid)"
        )
    if kind in ("result", "partial") and not force:
        raise InputError(
            f"output folder '{shown}' already holds a result: choose another --out, or pass "
            "--force to replace it"
        )
    return target


# ---------------------------------------------------------------------------- the claim
def _sibling(target: Path, kind: str) -> str:
    """The name of a lock or temporary folder beside ``target`` (short enough for NAME_MAX)."""
    name = target.name
    if len(name.encode()) > 120:
        digest = hashlib.sha256(name.encode()).hexdigest()[:16]
        name = name.encode()[:100].decode(errors="ignore") + "-" + digest
    return f".{name}.{kind}"


def _environment_error(exc: OSError, what: str, fix: str) -> InputError:
    reason = exc.strerror or type(exc).__name__
    return InputError(f"{what} ({reason}): {fix}")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


class _Lock:
    """An exclusive lock on a file beside the target: ``flock`` where there is one."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fd: int | None = None

    def _holder(self) -> int | None:
        try:
            text = self.path.read_text(encoding="ascii")
        except (OSError, UnicodeDecodeError):
            return None
        return int(text) if re.fullmatch(r"\d{1,10}\n?", text) else None

    def acquire(self, shown: str) -> None:
        def busy() -> InputError:
            pid = self._holder()
            holder = f" (process {pid})" if pid else ""
            return InputError(
                f"output folder '{shown}' is being written by another intervalsysid run"
                f"{holder}: wait for it to finish, or choose another --out"
            )

        try:
            import fcntl
        except ImportError:  # no flock (Windows): an exclusive create, stale if its pid is gone
            fcntl = None  # type: ignore[assignment]
        while True:
            # Never through a symbolic link: the lock is a file of ours, beside the target.
            flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0)
            flags |= getattr(os, "O_NOFOLLOW", 0)
            if fcntl is None:
                flags |= os.O_EXCL
            try:
                fd = os.open(self.path, flags, 0o644)
            except FileExistsError:
                pid = self._holder()
                if pid is None or _pid_alive(pid):
                    raise busy() from None
                with contextlib.suppress(OSError):
                    os.unlink(self.path)
                continue
            if fcntl is not None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    os.close(fd)
                    raise busy() from None
                # Its last holder may have removed the file between our open and our lock.
                try:
                    same = os.path.samestat(os.fstat(fd), os.stat(self.path))
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
            if os.fstat(fd).st_size and self._holder() is None:
                os.close(fd)  # never overwrite a file that is not one of our locks
                raise InputError(
                    f"'{self.path}' is in the way of the output folder's lock and was not "
                    "written by intervalsysid: remove it, or choose another --out"
                )
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            self.fd = fd
            return

    def release(self) -> None:
        if self.fd is None:
            return
        # Remove the file while still holding the lock, then let go of it.
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(self.fd)
        self.fd = None


class OutputFolder:
    """An output folder claimed by this process (see the module docstring for the rules).

    Made by :func:`claim_output_dir`; :meth:`writing` gives the temporary folder to write
    into and puts it in place on success.
    """

    def __init__(
        self, path: str | os.PathLike[str], force: bool = False, inputs: Iterable[Any] = ()
    ) -> None:
        self.shown = _display(path)
        self.force = force
        self.inputs = tuple(inputs)
        self.path = check_output_dir(path, force, self.inputs)
        self._lock = _Lock(self.path.parent / _sibling(self.path, "intervalsysid-lock"))
        self._created: list[Path] = []
        self.committed = False

    def __repr__(self) -> str:
        return f"OutputFolder({self.shown!r}, force={self.force})"

    # ------------------------------------------------------------------ claim / release
    def claim(self) -> OutputFolder:
        parent = self.path.parent
        missing = []
        p = parent
        while not p.exists():
            missing.append(p)
            p = p.parent
        try:
            for d in reversed(missing):
                os.mkdir(d)
                self._created.append(d)
            self._lock.acquire(self.shown)
        except OSError as exc:
            self._remove_created()
            raise _environment_error(
                exc, f"cannot write to '{parent}'", "choose a writable --out folder"
            ) from None
        except BaseException:
            self._remove_created()
            raise
        try:
            # Under the lock: check again (another run may have finished in between), and
            # remove what runs of this folder that were killed outright left behind.
            self.path = check_output_dir(self.shown, self.force, self.inputs)
            self._remove_stale()
        except BaseException:
            self.release()
            raise
        return self

    def release(self) -> None:
        self._lock.release()
        if not self.committed:
            self._remove_created()

    def _remove_created(self) -> None:
        for d in reversed(self._created):
            with contextlib.suppress(OSError):
                os.rmdir(d)  # only if still empty
        self._created = []

    def _remove_stale(self) -> None:
        parent = self.path.parent
        prefixes = (_sibling(self.path, "partial-"), _sibling(self.path, "old-"))
        for name in _entries(parent):
            if not name.startswith(prefixes):
                continue
            p = parent / name
            if os.path.islink(p) or not p.is_dir():
                continue
            kind, _ = _classify(p)
            manifest = _read_manifest(p) or {}
            ours = kind == "empty" or (
                kind in ("partial", "result")
                and manifest.get("target", self.path.name) == self.path.name
            )
            if ours:
                shutil.rmtree(p, ignore_errors=True)

    # ------------------------------------------------------------------ writing
    @contextmanager
    def writing(self, command: str = "") -> Iterator[Path]:
        """A temporary folder; on success it replaces the target, on failure it vanishes."""
        if self._lock.fd is None:
            raise RuntimeError("claim the output folder before writing into it")
        parent = self.path.parent
        try:
            tmp = Path(tempfile.mkdtemp(prefix=_sibling(self.path, "partial-"), dir=parent))
            _write_manifest(tmp, {"state": "partial", "target": self.path.name})
            # mkdtemp makes the folder private; a result gets the user's usual permissions.
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)
        except OSError as exc:
            raise _environment_error(
                exc, f"cannot write to '{parent}'", "choose a writable --out folder"
            ) from None
        try:
            yield tmp
            self._commit(tmp, command)
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            if exc.errno in _ENVIRONMENT_ERRNOS:
                raise _environment_error(
                    exc,
                    f"cannot write the results into '{self.shown}'",
                    "free space or choose another --out; nothing was replaced",
                ) from exc
            raise
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _commit(self, tmp: Path, command: str) -> None:
        files = [e for e in _entries(tmp) if e != MANIFEST]
        _write_manifest(tmp, {"state": "complete", "command": command, "files": files})
        target = self.path
        if not os.path.lexists(target):
            os.rename(tmp, target)
            self.committed = True
            return
        # Check again what is there now: a user may have added a file during the run.
        kind, foreign = _classify(target)
        if kind == "foreign" or (kind in ("result", "partial") and not self.force):
            raise InputError(
                f"output folder '{self.shown}' changed during the run (it now holds "
                f"{_names(foreign) or 'a result'}): nothing was replaced; choose another --out"
            )
        old_entries = _entries(target)
        if _exchange(tmp, target):
            # ``tmp`` now holds the previous folder: remove exactly what was checked.
            self.committed = True
            _remove_entries(tmp, old_entries)
            return
        old = Path(tempfile.mkdtemp(prefix=_sibling(target, "old-"), dir=target.parent))
        os.rmdir(old)
        os.rename(target, old)
        try:
            os.rename(tmp, target)
        except BaseException:
            os.rename(old, target)  # put the previous result back
            raise
        self.committed = True
        _remove_entries(old, old_entries)


def _write_manifest(folder: Path, fields: dict[str, Any]) -> None:
    record = {"written_by": "intervalsysid", "format": 1, **fields}
    (folder / MANIFEST).write_text(dumps_json(record) + "\n", encoding="utf-8")


def _remove_entries(folder: Path, names: list[str]) -> None:
    """Remove the checked files of a replaced folder, then the folder if it is empty."""
    for name in names:
        with contextlib.suppress(OSError):
            os.unlink(folder / name)
    with contextlib.suppress(OSError):
        os.rmdir(folder)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False if unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False  # a kernel or file system without it: the two-step rename
    raise OSError(err, os.strerror(err), os.fspath(a), None, os.fspath(b))


@contextmanager
def claim_output_dir(
    path: str | os.PathLike[str], force: bool = False, inputs: Iterable[Any] = ()
) -> Iterator[OutputFolder]:
    """Check and lock ``path`` for this process until the block ends.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "out"
    >>> with claim_output_dir(target) as folder:
    ...     with folder.writing("example") as tmp:
    ...         _ = (tmp / "result.json").write_text("{}")
    >>> sorted(p.name for p in target.iterdir())
    ['.intervalsysid', 'result.json']
    """
    folder = OutputFolder(path, force, inputs).claim()
    try:
        yield folder
    finally:
        folder.release()


@contextmanager
def atomic_output_dir(
    path: str | os.PathLike[str],
    force: bool = False,
    inputs: Iterable[Any] = (),
    command: str = "",
) -> Iterator[Path]:
    """Claim ``path`` and yield a temporary folder that becomes it on success.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "out"
    >>> with atomic_output_dir(target) as tmp:
    ...     _ = (tmp / "result.json").write_text("{}")
    >>> sorted(p.name for p in target.iterdir())
    ['.intervalsysid', 'result.json']
    """
    with claim_output_dir(path, force, inputs) as folder, folder.writing(command) as tmp:
        yield tmp


# ---------------------------------------------------------------------------- JSON
def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` as a whole or not at all (a temporary file renamed over it).

    Examples
    --------
    >>> import tempfile
    >>> f = Path(tempfile.mkdtemp()) / "a.txt"
    >>> write_text_atomic(f, "one"); write_text_atomic(f, "two"); f.read_text()
    'two'
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: str | os.PathLike[str], record: Any) -> None:
    """Write ``record`` (JSON-ready) with a stable layout: same record, same bytes.

    Objects are indented one key per line; a list of numbers (a polynomial, a matrix row,
    a ``[re, im]`` pair) stays on one line, so matrices read as matrices.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "r.json"
    >>> write_json(f, {"den": [1.0, -0.5], "A": [[0.5, 0.0], [0.0, 0.25]]})
    >>> print(f.read_text(), end="")
    {
      "den": [1.0, -0.5],
      "A": [
        [0.5, 0.0],
        [0.0, 0.25]
      ]
    }
    """
    Path(path).write_text(dumps_json(record) + "\n", encoding="utf-8")


def dumps_json(obj: Any, indent: int = 0) -> str:
    """The text :func:`write_json` writes.

    Examples
    --------
    >>> print(dumps_json({"a": [1, 2], "b": {"c": None}}))
    {
      "a": [1, 2],
      "b": {
        "c": null
      }
    }
    """
    pad = "  " * (indent + 1)
    end = "  " * indent
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{pad}{_encode(str(k))}: {dumps_json(v, indent + 1)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + end + "}"
    if isinstance(obj, (list, tuple)):
        # Scalars only (the exact types, checked at C speed; anything else the slow way):
        # one line.  A family file of 28 x 2 channels has some 10^5 such lists.
        if _SCALARS.issuperset(map(type, obj)) or all(
            not isinstance(v, (dict, list, tuple)) for v in obj
        ):
            return _encode(list(obj))
        items = [pad + dumps_json(v, indent + 1) for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + end + "]"
    return _encode(obj)


_SCALARS = frozenset({float, int, bool, str, type(None)})
# One encoder: json.dumps with options builds a new one at every call.
_encode = json.JSONEncoder(ensure_ascii=False, allow_nan=False).encode
