"""Argument types for the ``ftc-cosim`` commands: numbers checked at parse time."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from co_sim.errors import UsageError

__all__ = [
    "int_at_least",
    "positive_float",
    "seconds",
    "add_vehicle_option",
    "axis_value_list",
    "add_axis_option",
    "add_ki_option",
    "axis_values",
]


def int_at_least(low: int, what: str) -> Callable[[str], int]:
    """An argparse type: an integer ``>= low``; ``what`` names it in messages."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            msg = f"{text!r} is not an integer"
            raise argparse.ArgumentTypeError(msg) from None
        if value < low:
            msg = f"{what} must be >= {low}, got {value}"
            raise argparse.ArgumentTypeError(msg)
        return value

    return parse


def seconds(*, allow_zero: bool) -> Callable[[str], float]:
    """An argparse type: a finite time (s), > 0, or >= 0 with ``allow_zero``."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            msg = f"{text!r} is not a number of seconds"
            raise argparse.ArgumentTypeError(msg) from None
        ok = value >= 0.0 if allow_zero else value > 0.0
        if not (ok and math.isfinite(value)):
            bound = ">= 0" if allow_zero else "> 0"
            msg = f"{text!r} must be a time {bound} s"
            raise argparse.ArgumentTypeError(msg)
        return value

    return parse


def positive_float(what: str) -> Callable[[str], float]:
    """An argparse type: a finite number > 0 (no unit); ``what`` names it in messages."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            msg = f"{text!r} is not a number"
            raise argparse.ArgumentTypeError(msg) from None
        if not (value > 0.0 and math.isfinite(value)):
            msg = f"{what} must be a finite number > 0, got {text!r}"
            raise argparse.ArgumentTypeError(msg)
        return value

    return parse


def add_vehicle_option(parser: argparse.ArgumentParser, effect: str) -> None:
    """``--vehicle NAME|FILE``: a built-in vehicle or a vehicle TOML file (SPEC sec. 8)."""
    from co_sim.scenario.vehicle_file import BUILTIN_VEHICLES

    parser.add_argument(
        "--vehicle",
        metavar="NAME|FILE",
        help=f"the vehicle: a built-in ({', '.join(BUILTIN_VEHICLES)}) or a vehicle TOML file"
        f" ({effect})",
    )


def axis_value_list(option: str, *, allow_zero: bool = False) -> Callable[[str], list[float]]:
    """An argparse type: one command-line word of axis values, commas also separating them.

    ``"2"`` gives ``[2.0]`` and ``"2,2,2,1,1,1"`` six values (the older spelling
    of ``replay --gains``); each value must be finite and > 0, or >= 0 with
    ``allow_zero``. ``option`` names the option in messages.
    """
    bound = ">= 0" if allow_zero else "> 0"

    def parse(text: str) -> list[float]:
        values = []
        for word in text.split(","):
            try:
                value = float(word)
            except ValueError:
                if word.strip():
                    msg = f"{word.strip()!r} is not a number"
                else:
                    msg = f"{text!r} has an empty value between commas"
                raise argparse.ArgumentTypeError(msg) from None
            if not (math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)):
                msg = f"{option} must be finite and {bound}, got {word.strip()}"
                raise argparse.ArgumentTypeError(msg)
            values.append(value)
        return values

    return parse


class _Flattened(argparse.Action):
    """Store the values of every word of a ``nargs="+"`` option as one flat list."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        setattr(namespace, self.dest, [v for word in values for v in word])


def add_axis_option(
    parser: argparse.ArgumentParser,
    option: str,
    *,
    metavar: str,
    help: str,
    allow_zero: bool = False,
) -> None:
    """``OPTION V [V ...]``: one value per task axis, one for all axes or six.

    The values are space-separated words (commas also separate them inside a
    word); each is finite and > 0 (>= 0 with ``allow_zero``), checked when
    parsing. The option's value is the flat list of floats; :func:`axis_values`
    turns it into the six axis values (x, y, z, roll, pitch, yaw) and refuses
    another count.
    """
    parser.add_argument(
        option,
        nargs="+",
        type=axis_value_list(option, allow_zero=allow_zero),
        action=_Flattened,
        metavar=metavar,
        help=help,
    )


def add_ki_option(parser: argparse.ArgumentParser, effect: str) -> None:
    """``--ki K [K ...]``: integral gains (1/s^3), one for every axis or six (SPEC sec. 9)."""
    add_axis_option(
        parser,
        "--ki",
        metavar="KI",
        help="integral gains (1/s^3): one for all axes or six (x, y, z, roll, pitch, yaw); "
        f"0 is the paper's law ({effect})",
        allow_zero=True,
    )


def axis_values(values: list[float], option: str) -> list[float]:
    """One value for every axis, or six: the six axis values (x, y, z, roll, pitch, yaw).

    Raises
    ------
    UsageError
        For another count.
    """
    if len(values) == 1:
        return values * 6
    if len(values) != 6:
        msg = f"{option} takes one value or six (x, y, z, roll, pitch, yaw), got {len(values)}"
        raise UsageError(msg)
    return list(values)
