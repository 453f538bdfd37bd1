"""A read-only mapping with case-insensitive keys, whose missing-key error lists the known ones."""

from collections.abc import Iterator, Mapping
from typing import Generic, TypeVar

V = TypeVar("V")


class UnknownKeyError(KeyError):
    """A key that is not in a [`Lookup`][jaxcontact.Lookup]; the message names the known keys."""

    def __str__(self) -> str:  # KeyError would print the message in quotes
        return str(self.args[0])


class Lookup(Mapping, Generic[V]):
    """A read-only `{key: value}` mapping whose string keys match case-insensitively
    (`materials()["ss"]` is `materials()["SS"]`), in the order given, and whose missing-key error
    (a `KeyError`) lists the known keys.

    **Arguments:**

    - `items`: `(key, value)` pairs, or a mapping; keys must differ case-insensitively.
    - `what`: what the keys name, for the error message (e.g. `"material"`).
    """

    def __init__(self, items, what: str = "key"):
        self._items = dict(items)
        self._what = what
        self._folded = {k.casefold(): k for k in self._items}
        if len(self._folded) != len(self._items):
            raise ValueError(f"keys that differ only in case: {sorted(self._items)}")

    def key(self, key: str) -> str:
        """The stored spelling of `key`; raises `KeyError` naming the known keys."""
        if key in self._items:
            return key
        if isinstance(key, str) and key.casefold() in self._folded:
            return self._folded[key.casefold()]
        raise UnknownKeyError(f"unknown {self._what} {key!r}; known: {', '.join(self._items)}")

    def __getitem__(self, key: str) -> V:
        return self._items[self.key(key)]

    def __contains__(self, key) -> bool:
        return isinstance(key, str) and (key in self._items or key.casefold() in self._folded)

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"Lookup({self._items!r})"
