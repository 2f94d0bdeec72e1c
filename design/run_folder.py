"""Output folders written as one unit, one writer at a time.

* :func:`folder_lock`: an exclusive lock file (``.flutterquell.lock``, ``flock``) per output
  folder; a second writer gets :class:`~design.errors.FolderInUseError` ("folder in use")
  at once instead of racing. The lock is released when the holder exits, even by SIGKILL
  (then the empty lock file stays until the next writer); the holder removes the file when
  it is done. It is re-entrant within one process (a command that locks its folder may call
  writers that lock it again).
* :func:`write_files`: stage every file in a hidden folder inside the target, record the
  list in a commit journal (written atomically), then move the files in, the ``primary``
  file (e.g. ``design.json``) last. A kill at any moment leaves either the old files or a
  journal that the next writer (or :func:`recover`) completes, so a step's outputs are
  always mutually consistent; stale staging folders are removed.
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from .errors import BadInputError, FolderInUseError

try:                                      # POSIX; elsewhere the lock is a no-op
    import fcntl
except ImportError:                       # pragma: no cover
    fcntl = None

LOCK_NAME = ".flutterquell.lock"
JOURNAL_NAME = ".flutterquell.commit.json"
STAGE_PREFIX = ".flutterquell.stage-"

_held: dict[Path, list] = {}              # folder -> [open lock file, depth]


def _writable_folder(out: Path, create: bool) -> Path:
    """``out`` resolved (and created if ``create``); a bad or unwritable path is a keyed input error."""
    out = out.resolve()
    if not out.exists():
        parent = next((p for p in out.parents if p.exists()), None)
        if parent is None or not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise BadInputError(f"{out}: cannot create the output folder ({parent} is not a writable folder)")
        if not create:
            return out
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise BadInputError(f"{out}: cannot create the output folder ({e.strerror or e})") from None
    if not out.is_dir():
        raise BadInputError(f"{out}: not a folder")
    if not os.access(out, os.W_OK | os.X_OK):
        raise BadInputError(f"{out}: the output folder is not writable")
    return out


def check_output_path(path) -> Path:
    """An output folder option: non-empty, and writable or creatable (nothing is created)."""
    if path is None or str(path).strip() == "":
        raise BadInputError("--out: an output folder is needed (got an empty path)")
    return _writable_folder(Path(path), create=False)


@contextlib.contextmanager
def folder_lock(folder):
    """Hold the folder's exclusive lock for the ``with`` block.

    A folder created here is removed again if the block fails and leaves it empty, so a
    failing step leaves nothing behind."""
    existed = Path(folder).resolve().exists()
    out = _writable_folder(Path(folder), create=True)
    if out in _held:
        _held[out][1] += 1
        try:
            yield out
        finally:
            _held[out][1] -= 1
        return
    fh = _acquire(out)
    _held[out] = [fh, 1]
    try:
        yield out
    except BaseException:
        if not existed and [p.name for p in out.iterdir()] == [LOCK_NAME]:
            _release(out, fh)
            out.rmdir()
            fh = None
        raise
    finally:
        del _held[out]
        if fh is not None:
            _release(out, fh)


def _acquire(out: Path):
    """The open, flock-ed lock file of ``out`` (the file at the path, not an unlinked one)."""
    for _ in range(10):
        fh = open(out / LOCK_NAME, "a+")
        if fcntl is None:
            return fh
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            who = fh.read().strip() or "another process"
            fh.close()
            raise FolderInUseError(f"{out}: folder in use by another flutterquell run ({who}); "
                                   "wait for it to finish or use another folder") from None
        try:
            same = os.fstat(fh.fileno()).st_ino == os.stat(out / LOCK_NAME).st_ino
        except FileNotFoundError:
            same = False
        if same:                          # not a file the previous holder just removed
            fh.seek(0)
            fh.truncate()
            fh.write(f"pid {os.getpid()}\n")
            fh.flush()
            return fh
        fh.close()
    raise FolderInUseError(f"{out}: could not take the folder lock (it keeps changing hands)")


def _release(out: Path, fh) -> None:
    """Remove the lock file, then release the lock (a waiter re-checks the inode)."""
    try:
        (out / LOCK_NAME).unlink(missing_ok=True)
    finally:
        fh.close()


def _commit(out: Path, journal: dict) -> None:
    stage = out / journal["stage"]
    for name in journal["files"]:
        src = stage / name
        if src.exists():
            dst = out / name
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
    shutil.rmtree(stage, ignore_errors=True)
    (out / JOURNAL_NAME).unlink(missing_ok=True)


def recover(folder) -> None:
    """Complete an interrupted :func:`write_files` and remove stale staging folders."""
    out = Path(folder)
    jp = out / JOURNAL_NAME
    if jp.is_file():
        try:
            journal = json.loads(jp.read_text(encoding="utf-8"))
            names = journal["files"]
            if not (isinstance(names, list) and all(isinstance(n, str) and ".." not in n for n in names)
                    and str(journal["stage"]).startswith(STAGE_PREFIX)):
                raise ValueError("bad journal")
        except (OSError, ValueError, KeyError, TypeError):
            jp.unlink(missing_ok=True)
        else:
            _commit(out, journal)
    for stale in out.glob(f"{STAGE_PREFIX}*"):
        shutil.rmtree(stale, ignore_errors=True)
    for stale in out.parent.glob(f".{out.name}.*"):   # temp folders of earlier versions
        if stale.is_dir() and not stale.name.startswith((f".{out.name}.new.", f".{out.name}.old.")):
            shutil.rmtree(stale, ignore_errors=True)


def write_files(out_dir, files: dict, primary: str | None = None) -> Path:
    """Write ``files`` {relative name: str | bytes} into ``out_dir`` as one unit (see above)."""
    for name in files:
        if name.startswith(("/", "\\")) or ".." in Path(name).parts:
            raise BadInputError(f"refusing to write {name!r}: not a relative file name")
    with folder_lock(out_dir) as out:
        recover(out)
        stage = Path(tempfile.mkdtemp(prefix=STAGE_PREFIX, dir=out))
        try:
            for name, data in files.items():
                p = stage / name
                p.parent.mkdir(parents=True, exist_ok=True)
                if isinstance(data, bytes):
                    p.write_bytes(data)
                else:
                    p.write_text(data, encoding="utf-8")
            order = sorted(n for n in files if n != primary) + ([primary] if primary in files else [])
            journal = {"stage": stage.name, "files": order}
            tmp = stage / JOURNAL_NAME
            tmp.write_text(json.dumps(journal), encoding="utf-8")
            os.replace(tmp, out / JOURNAL_NAME)     # the commit point
        except OSError as e:                         # disk full, read-only: name the target
            shutil.rmtree(stage, ignore_errors=True)
            raise BadInputError(f"{out}: cannot write {', '.join(sorted(files))} "
                                f"({e.strerror or e}); nothing was changed") from None
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise
        _commit(out, journal)
    return out
