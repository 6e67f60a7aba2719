"""Perceived features and motion commands shared by a tree's nodes, on a py_trees blackboard.

py_trees keeps one process-wide storage; each :class:`FeatureBoard` works in its own
namespace so two policies (or two test trees) in one process never read each other's keys.
"""
from __future__ import annotations

import itertools
from typing import Any

import py_trees

_MISSING = object()
_ids = itertools.count()


class FeatureBoard:
    """A namespaced key-value store; keys are registered on first use."""

    def __init__(self, namespace: str | None = None):
        self.namespace = namespace or f"/az_policy_{next(_ids)}"
        self._client = py_trees.blackboard.Client(name=f"board{self.namespace}", namespace=self.namespace)
        self._keys: set[str] = set()

    def _register(self, key: str) -> None:
        if key not in self._keys:
            self._client.register_key(key=key, access=py_trees.common.Access.WRITE)  # write implies read
            self._keys.add(key)

    def set(self, key: str, value: Any) -> None:
        self._register(key)
        self._client.set(key, value, overwrite=True)

    def get(self, key: str, default: Any = _MISSING) -> Any:
        self._register(key)  # a key a behaviour wrote is readable here too
        if self._client.exists(key):
            return self._client.get(key)
        if default is _MISSING:
            raise KeyError(f"{key!r} not on the blackboard {self.namespace} (has {sorted(self.keys())})")
        return default

    def has(self, key: str) -> bool:
        self._register(key)
        return self._client.exists(key)

    def update(self, **values: Any) -> None:
        for k, v in values.items():
            self.set(k, v)

    def increment(self, key: str, by: int = 1, start: int = 0) -> int:
        value = self.get(key, start) + by
        self.set(key, value)
        return value

    def keys(self) -> list[str]:
        return [k for k in self._keys if self._client.exists(k)]

    def as_dict(self) -> dict[str, Any]:
        return {k: self._client.get(k) for k in self.keys()}

    def clear(self) -> None:
        """Forget every value (a new episode), keeping the namespace."""
        for k in list(self._keys):
            self._client.unset(k)

    def close(self) -> None:
        """Release the namespace in py_trees' global storage."""
        self._client.unregister(clear=True)
        self._keys.clear()

    __getitem__ = get
    __setitem__ = set
    __contains__ = has
