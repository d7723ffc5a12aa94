"""A bounded per-process cache of what depends on a scene alone (compiled models, navmesh grids)."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")


class SceneCache(Generic[V]):
    """Least-recently-used values per key, at most `size` of them.

    A key of ``None`` (a scene with no deterministic recipe, e.g. built from a custom layout)
    is never cached: its value is made every time.
    """

    def __init__(self, size: int):
        self.size = size
        self._items: OrderedDict[Hashable, V] = OrderedDict()

    def get(self, key: Hashable | None, make: Callable[[], V]) -> V:
        """The value of `key`, made with `make()` (and kept) if it is not here yet."""
        if key is None:
            return make()
        value = self._items.get(key)
        if value is None:
            value = self._items[key] = make()
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        else:
            self._items.move_to_end(key)
        return value
