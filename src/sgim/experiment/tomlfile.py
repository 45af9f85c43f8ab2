"""Reading a TOML file as an experiment file may be hostile: UTF-8 only, bounded in size, key length and depth.

``tomllib`` takes quadratic time in the dotted parts of a key and recurses on nesting; both are bounded here
before and after parsing, so any file is one line (``SpecError`` naming it), never a traceback or a hang.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from .errors import SpecError

MAX_TOML_BYTES = 16 * 2**20     # an experiment file is text a person writes: 100,000 seeds fit in 1 MB
MAX_KEY_PARTS = 1000            # dots in a key or table header: tomllib takes quadratic time in them
MAX_DEPTH = 64                  # nesting of tables and arrays: deeper is a generated file, not an experiment


def read_toml(path: str | Path) -> dict[str, Any]:
    """The tables of a TOML file; ``SpecError`` naming the file for anything that is not a reasonable one."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise SpecError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise SpecError(f"{path}: a directory, not a TOML file") from None
    if len(raw) > MAX_TOML_BYTES:
        raise SpecError(f"{path}: {len(raw):,} bytes is too large for an experiment file (at most "
                        f"{MAX_TOML_BYTES:,})")
    try:
        text = raw.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        hint = " (it looks like UTF-16: save it as UTF-8)" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise SpecError(f"{path}: not UTF-8 text (byte {exc.start}){hint}; TOML files are UTF-8") from None
    for number_, line in enumerate(text.splitlines(), 1):
        stripped = line.lstrip()
        key = stripped if stripped.startswith("[") else stripped.partition("=")[0]
        if key.count(".") > MAX_KEY_PARTS:
            raise SpecError(f"{path}: line {number_}: a key of more than {MAX_KEY_PARTS} dotted parts")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML ({exc})") from None
    except RecursionError:
        raise SpecError(f"{path}: nested too deeply (at most {MAX_DEPTH} levels of tables and arrays)") from None
    stack = [(data, 1)]
    while stack:                                    # no recursion: the nesting is what is being checked
        value, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise SpecError(f"{path}: nested too deeply (at most {MAX_DEPTH} levels of tables and arrays)")
        children = value.values() if isinstance(value, dict) else value
        stack += [(child, depth + 1) for child in children if isinstance(child, dict | list)]
    return data
