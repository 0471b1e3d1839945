"""TOML values for the generated files, written by a serializer (tomli-w), never by string formatting.

A robot name, joint name or file name from an untrusted URDF may hold quotes, newlines or control
characters; each is written here as one TOML literal, so it can never end its string or start a key.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import tomli_w

from rwsdk.errors import ValidationError


def literal(value: str | int | float | bool | Sequence[Any], field: str = "value") -> str:
    """``value`` as one inline TOML literal (strings escaped by tomli-w; arrays inline, one element after another).

    Raises:
        ValidationError: a string that is not Unicode text (a lone surrogate from an undecodable file name) or a
            non-finite number (``field`` names it).
    """
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(literal(v, field) for v in value) + "]"
    if isinstance(value, str):
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise ValidationError(field, "Unicode text", repr(value)) from None
    elif isinstance(value, float) and not math.isfinite(value):
        raise ValidationError(field, "a finite number", repr(value))
    elif not isinstance(value, (int, bool, float)):
        raise ValidationError(field, "a string, number or array", type(value).__name__)
    text = tomli_w.dumps({"v": value})
    return text[len("v = ") :].rstrip("\n")


def document(data: dict[str, Any]) -> str:
    """A whole TOML document (pyproject.toml) from ``data``."""
    return tomli_w.dumps(data)
