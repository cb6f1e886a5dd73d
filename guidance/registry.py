"""A live, read-only tuple of the names in a registry (planners, guidance laws)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

__all__ = ["LiveNames"]


class LiveNames(Sequence[str]):
    """A read-only tuple of names that follows a registry (later registrations included).

    It compares equal to the tuple of its names and prints as one, so ``name in METHODS`` and
    ``", ".join(METHODS)`` always see what is registered now.

    Parameters
    ----------
    names : callable
        Returns the current names.
    """

    def __init__(self, names: Callable[[], tuple[str, ...]]) -> None:
        self._names = names

    def __getitem__(self, index):  # type: ignore[override]
        return self._names()[index]

    def __len__(self) -> int:
        return len(self._names())

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __contains__(self, value: object) -> bool:
        return value in self._names()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (tuple, list, LiveNames)):
            return self._names() == tuple(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return repr(self._names())
