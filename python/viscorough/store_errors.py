"""The errors and the warning of a results store (:mod:`viscorough.store`
re-exports them), in a module of their own so that the parts of the store
(:mod:`viscorough.store_integrity`, :mod:`viscorough.store_lock`) raise the
same classes as the store itself.
"""

from __future__ import annotations

__all__ = ["StoreBusyError", "StoreDamagedError", "StoreMismatchError", "StoreWarning"]


class StoreMismatchError(ValueError):
    """The store holds the results of a different study (or is no store)."""


class StoreDamagedError(StoreMismatchError):
    """Files of the store were lost or changed after they were written: its data
    cannot be trusted. The message names each case and file."""


class StoreBusyError(RuntimeError):
    """Another live process is running a study on this store (or replaced it)."""


class StoreWarning(UserWarning):
    """A note on a store read or resumed: damaged cases recomputed, a store
    written before the checksums."""
