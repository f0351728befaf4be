"""Reading a TOML file into a checked object, with errors that name the file."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Callable, TypeVar

T = TypeVar("T")


def load_toml(path, parse: Callable[[dict], T], error: type[ValueError]) -> T:
    """``parse`` the file's table; a read or parse error is ``error`` prefixed by the path."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as problem:
        raise error(f"{path}: cannot read TOML ({problem})") from None
    try:
        return parse(data)
    except error as problem:
        raise error(f"{path}: {problem}") from None
