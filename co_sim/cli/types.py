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


def add_ki_option(parser: argparse.ArgumentParser, effect: str) -> None:
    """``--ki K [K ...]``: integral gains (1/s^3), one for every axis or six (SPEC sec. 9)."""
    parser.add_argument(
        "--ki",
        nargs="+",
        type=_nonnegative_gain,
        metavar="KI",
        help="integral gains (1/s^3): one for all axes or six (x, y, z, roll, pitch, yaw); "
        f"0 is the paper's law ({effect})",
    )


def _nonnegative_gain(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        msg = f"{text!r} is not a number"
        raise argparse.ArgumentTypeError(msg) from None
    if not (math.isfinite(value) and value >= 0.0):
        msg = f"--ki must be finite and >= 0, got {text}"
        raise argparse.ArgumentTypeError(msg)
    return value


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
