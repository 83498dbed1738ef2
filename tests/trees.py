"""Reading nested plain data in tests: config trees and JSON schemas, typed ``object``."""

from __future__ import annotations

from collections.abc import Mapping


def at(tree: object, *keys: str) -> object:
    """The value at ``keys`` in nested mappings; fails the test where one is no mapping."""
    for key in keys:
        assert isinstance(tree, Mapping), f"{key!r}: not in a mapping, {tree!r}"
        tree = tree[key]
    return tree
