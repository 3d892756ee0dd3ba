"""The dense-array cap of the n-D set kernels: fail with a clear error before allocating.

:data:`MAX_DENSE_ENTRIES` is read at call time, so it can be lowered (e.g. in tests) by
assignment to ``hierstl.sets.memory.MAX_DENSE_ENTRIES``.
"""

from __future__ import annotations

from hierstl.errors import SetTooLargeError

__all__ = ["MAX_DENSE_ENTRIES", "chunk_rows", "guard_entries"]

#: Largest number of entries of one dense intermediate array that an n-D set operation may
#: allocate at once (2**25 entries = 256 MiB of float64). Operations that can work in chunks
#: (vertex checks, point deduplication) split their work to stay below it and stay exact; those
#: that cannot (the candidate points of an n-D Minkowski sum) raise :class:`SetTooLargeError`
#: *before* allocating. Read at call time, so it can be lowered (e.g. in tests) by assignment.
MAX_DENSE_ENTRIES = 2**25



def guard_entries(what: str, shape: tuple[int, ...], detail: str) -> None:
    """Raise :class:`SetTooLargeError` if an array of ``shape`` would exceed the cap.

    Parameters
    ----------
    what : str
        The operation, named in the message.
    shape : tuple of int
        The shape of the array that would be allocated.
    detail : str
        What the caller can do instead (ends the message).

    Raises
    ------
    SetTooLargeError
        If the array would hold more than :data:`MAX_DENSE_ENTRIES` entries.
    """
    entries = 1
    for k in shape:
        entries *= int(k)
    if entries > MAX_DENSE_ENTRIES:
        dims = " × ".join(str(int(k)) for k in shape)
        raise SetTooLargeError(
            f"{what}: would allocate a {dims} array ({entries * 8 / 2**30:.2f} GiB of float64), "
            f"above MAX_DENSE_ENTRIES = {MAX_DENSE_ENTRIES} entries "
            f"(hierstl.sets.memory.MAX_DENSE_ENTRIES); {detail}"
        )


def chunk_rows(row_entries: int, what: str, shape: tuple[int, ...], detail: str) -> int:
    """Rows per chunk so that a chunk of ``row_entries``-entry rows stays below the cap.

    Parameters
    ----------
    row_entries : int
        Entries of one row.
    what : str
        The operation, named in the message if a single row is too large.
    shape : tuple of int
        The whole array's shape (its trailing axes make one row).
    detail : str
        What the caller can do instead.

    Returns
    -------
    int
        The number of rows per chunk (at least 1).

    Raises
    ------
    SetTooLargeError
        If a single row already exceeds the cap.
    """
    guard_entries(what, (1, *shape[1:]), detail)  # a single row must fit
    return max(1, MAX_DENSE_ENTRIES // max(1, int(row_entries)))
