"""One bounded least-recently-used cache for every memo of the env: compiled models and navmesh
grids per scene recipe, compiled scenes and rendered observations per env, and the navmesh's
pose-keyed answers."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class LRU(Generic[K, V]):
    """At most ``size`` values; adding one more pushes out the least recently used.

    Args:
        size: The bound (at least 1).
        on_evict: Called with each value pushed out (e.g. to free a GL context now, not at GC).
    """

    def __init__(self, size: int, on_evict: Callable[[V], None] | None = None):
        if size < 1:
            raise ValueError(f"an LRU holds at least 1 value, got size={size}")
        self.size = size
        self.on_evict = on_evict
        self._items: OrderedDict[K, V] = OrderedDict()

    def get(self, key: K) -> V | None:
        """The value of ``key`` (now the most recently used), or None."""
        value = self._items.get(key)
        if value is not None:
            self._items.move_to_end(key)
        return value

    def put(self, key: K, value: V) -> None:
        """Keep ``value`` under ``key``, pushing out the oldest beyond ``size`` (never this one)."""
        self._items[key] = value
        self._items.move_to_end(key)
        while len(self._items) > self.size:
            _, old = self._items.popitem(last=False)
            if self.on_evict is not None:
                self.on_evict(old)

    def get_or_make(self, key: K | None, make: Callable[[], V]) -> V:
        """The value of ``key``, made with ``make()`` (and kept) if it is not here yet. A key of
        None (e.g. a scene with no deterministic recipe) is never cached: made every time."""
        if key is None:
            return make()
        value = self.get(key)
        if value is None:
            value = make()
            self.put(key, value)
        return value

    def values(self) -> Iterator[V]:
        return iter(list(self._items.values()))

    def clear(self) -> None:
        """Forget everything (``on_evict`` is not called)."""
        self._items.clear()

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: object) -> bool:
        return key in self._items
