"""The lock of a results store's one writer, and what runs killed while
creating or deleting a store leave behind.

One writer at a time. A run holds ``viscorough.lock`` in the store with an
exclusive ``flock`` while it writes (the kernel releases it when the process
dies, so a killed run's store is taken over at once and two runs never both
take it over); ``overwrite`` takes the same lock before it moves the old store
away, so a live run's store is never deleted; and taking the lock checks that
the store is still the one opened (``store_id``, in
:meth:`viscorough.store.ResultStore.lock`), so a run never writes into a store
another run has just put in its place.

A store is created in a temporary folder ``.NAME.<id>.creating``, held by the
lock file beside it, then renamed into place; a temporary folder whose creator
was killed is removed by the next run on the store, and so is a deleted store
(``.NAME.<id>.deleting``) a killed run left.
"""

from __future__ import annotations

import glob
import os
import shutil
import socket
import uuid
from pathlib import Path
from typing import List, Optional

from .store_errors import StoreBusyError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None
    import msvcrt

__all__: List[str] = []

_LOCK = "viscorough.lock"


def _try_lock(descriptor: int, file: Path) -> bool:
    """Take the lock if no one holds it; False if someone does."""
    try:
        if fcntl is not None:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        else:  # pragma: no cover - Windows
            msvcrt.locking(descriptor, msvcrt.LK_NBLCK, 1)
    except (BlockingIOError, PermissionError):
        return False
    except OSError as error:
        os.close(descriptor)
        raise StoreBusyError(f"cannot lock {file} ({error}): its file system does "
                             "not support file locks; put the store on one that "
                             "does (a local disk)") from None
    return True


class _FileLock:
    """An exclusive lock on a file (flock): held until release() or the death
    of this process (kill -9 included: the kernel drops it). The file names
    its holder, for the message of whoever is refused."""

    def __init__(self, file: Path, descriptor: int):
        self.file = file
        self._descriptor: Optional[int] = descriptor

    @classmethod
    def acquire(cls, file: Path, what) -> "_FileLock":
        """Raises StoreBusyError if a live process holds it, FileNotFoundError if
        its folder is gone."""
        while True:
            descriptor = os.open(file, os.O_RDWR | os.O_CREAT, 0o644)
            if not _try_lock(descriptor, file):
                os.lseek(descriptor, 0, os.SEEK_SET)
                holder = os.read(descriptor, 256).decode(errors="replace").split()
                os.close(descriptor)
                who = f"process {' on '.join(holder[:2])}" if holder else \
                    "another process"  # it has not yet written its name
                raise StoreBusyError(f"{what} is in use by {who}; wait for it to "
                                     "finish")
            try:
                same = os.path.samestat(os.stat(file), os.fstat(descriptor))
            except FileNotFoundError:
                same = False
            if same:
                break
            # Its last holder removed it while this process opened it: the file
            # now at that name (if any) is the lock.
            os.close(descriptor)
        os.ftruncate(descriptor, 0)
        os.write(descriptor, f"{os.getpid()} {socket.gethostname()}\n".encode())
        return cls(file, descriptor)

    def release(self) -> None:
        if self._descriptor is None:
            return
        try:
            # Removed while still held, so that no one locks a file on its way out.
            if os.path.samestat(os.stat(self.file), os.fstat(self._descriptor)):
                os.unlink(self.file)
        except FileNotFoundError:
            pass
        finally:
            os.close(self._descriptor)
            self._descriptor = None


class _LostCreationRace(Exception):
    """Another run created the store first."""


def _remove_leftovers(path: Path) -> None:
    """Remove what runs killed while creating or deleting the store at `path`
    left beside it; a creation in progress holds its lock file and is kept."""
    if not path.parent.is_dir():
        return
    prefix = glob.escape(f".{path.name}.")
    for trash in path.parent.glob(prefix + "*.deleting"):
        shutil.rmtree(trash, ignore_errors=True)  # a deleted store on its way out
    markers = path.parent.glob(prefix + "*.creating.lock")
    leftovers = set(path.parent.glob(prefix + "*.creating")) | {
        marker.with_suffix("") for marker in markers}
    for temporary in sorted(leftovers):
        try:
            marker = _FileLock.acquire(temporary.with_name(temporary.name + ".lock"),
                                       temporary)
        except (StoreBusyError, OSError):
            continue  # its run is creating the store now
        try:
            shutil.rmtree(temporary, ignore_errors=True)
        finally:
            marker.release()


def _delete_store(path: Path) -> None:
    """Delete the folder at `path` (overwrite), unless a live run holds it."""
    if not path.is_dir():
        path.unlink()
        return
    try:
        held = _FileLock.acquire(path / _LOCK, path)
    except FileNotFoundError:
        return  # already gone
    trash = path.with_name(f".{path.name}.{uuid.uuid4().hex}.deleting")
    try:
        os.rename(path, trash)  # at once: no run sees it half deleted
        held.file = trash / _LOCK
    finally:
        held.release()
    shutil.rmtree(trash, ignore_errors=True)
