"""Reading a user's TOML file (scenario or vehicle) into plain data, one message per failure."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from co_sim.errors import UsageError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["read_toml"]


def read_toml(path: Path, text: str, kind: str, error: type[UsageError]) -> dict[str, Any]:
    """The table of the TOML file ``path``, a ``kind`` file named ``text`` in messages.

    Raises
    ------
    error
        ``cannot read {kind} file ...`` (an OS or encoding error) or
        ``{kind} file ... is not valid TOML: ...``.
    """
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        msg = f"cannot read {kind} file {text!r}: {exc}"
        raise error(msg) from None
    except tomllib.TOMLDecodeError as exc:
        msg = f"{kind} file {text!r} is not valid TOML: {exc}"
        raise error(msg) from None
