"""Command-line values of typed dataclass fields: argparse ``type=`` converters from annotations,
and Python literals for free-form ``KEY=VALUE`` options."""

from __future__ import annotations

import argparse
import ast
import types
import typing
from typing import Any


def literal(text: str) -> Any:
    """A CLI value: Python literal if it parses (1, 0.5, None, (1, 2)), else the string."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def argtype(tp: Any) -> Any:
    """argparse ``type=`` for a field annotation (int, float, str, optional ones)."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) in (typing.Union, types.UnionType) and type(None) in args:
        inner = [a for a in args if a is not type(None)]
        conv = argtype(inner[0]) if len(inner) == 1 else str

        def optional(text: str) -> Any:
            return None if text.lower() in ("none", "null") else conv(text)

        return optional
    if tp is bool:

        def boolean(text: str) -> bool:
            low = text.lower()
            if low in ("true", "1", "yes", "on"):
                return True
            if low in ("false", "0", "no", "off"):
                return False
            raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")

        return boolean
    if tp is int:
        return lambda text: int(float(text)) if "e" in text.lower() else int(text)
    if tp is float:
        return float
    return str
