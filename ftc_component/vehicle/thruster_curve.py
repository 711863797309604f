"""A thruster's measured curve: command -> thrust and current, deadband, inverse (SPEC sec. 10).

A real thruster's ESC takes a command (a PWM pulse width in us, or a normalised -1..1);
the thrust and the motor current it gives are a measured table of (command, thrust N,
current A), interpolated linearly between rows and clipped at the table's ends. The
thrust is exactly zero over one interval of commands (the deadband), which contains the
neutral command.

The forward maps use the arithmetic of the plant's C functions (``fmu_src/model/
thruster_curve.c``), ``y0 + (y1 - y0) * ((c - c0) / (c1 - c0))`` on the segment
``c0 <= c < c1``, so that Python and the FMU give the same numbers, and a command on a
row gives exactly that row's values.

The inverse (thrust -> command) compensates the deadband: a non-zero thrust maps to the
command just outside the deadband that gives it (for ``F > 0`` the smallest command with
``curve(command) = F``, for ``F < 0`` the largest), exactly zero maps to the neutral
command, and a thrust beyond the curve's range maps to the end command.

Everything here takes arrays or floats; reading curve files is ``co_sim``'s job.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Sequence
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np

from ..errors import ConfigurationError
from .validation import PLAUSIBLE

__all__ = [
    "MIN_CURVE_ROWS",
    "MAX_CURVE_ROWS",
    "COMMAND_MAX",
    "ThrusterCurve",
    "curve_commands",
    "command_map",
    "command_map_source",
    "curve_thrusts",
    "curve_currents",
    "slew_limit",
]

MIN_CURVE_ROWS = 3
"""Fewest rows of a curve: one each for full reverse, neutral and full forward."""

MAX_CURVE_ROWS = 1000
"""Most rows of a curve.

Blue Robotics' full T200 table has 201 rows (1100-1900 us in steps of 4 us); 1000 is
far past any measured table and keeps the plant FMU's curve parameters (3 per row per
thruster) and the binary searches bounded.
"""

COMMAND_MAX = 1.0e9
"""Largest command magnitude of a row.

A PWM width is some 1000-2000 us and a normalised command lies within 1; the bound only
keeps the differences of commands (the interpolation's denominators) finite.
"""

_THRUST_MAX = PLAUSIBLE["max_forward"].high
"""Largest thrust magnitude of a row (N): the vehicle's plausible thrust limit."""

_CURRENT_MAX = PLAUSIBLE["I_stall"].high
"""Largest current of a row (A): the vehicle's plausible current."""

_COLUMNS = ("command", "thrust", "current")


def _row_entry(i: int, name: str, value: Any) -> float:
    """Entry ``name`` of row ``i`` (1-based) as a finite float, or a ``ConfigurationError``."""
    if isinstance(value, bool) or not isinstance(value, Real):
        msg = f"row {i}: {name} {value!r} is not a number"
        raise ConfigurationError(msg)
    number = float(value)
    if not math.isfinite(number):
        msg = f"row {i}: {name} {number!r} is not a finite number"
        raise ConfigurationError(msg)
    high = {"command": COMMAND_MAX, "thrust": _THRUST_MAX, "current": _CURRENT_MAX}[name]
    if abs(number) > high:
        msg = f"row {i}: {name} {number!r} is larger in magnitude than the plausible {high:g}"
        raise ConfigurationError(msg)
    if name == "current" and number < 0.0:
        msg = f"row {i}: current {number!r} A is negative"
        raise ConfigurationError(msg)
    return number + 0.0  # -0.0 -> 0.0: a zero is one zero


def _parse_rows(rows: Any) -> tuple[tuple[float, float, float], ...]:
    """``rows`` as a tuple of (command, thrust, current) float triples, each entry checked."""
    if isinstance(rows, (str, bytes)) or not isinstance(rows, (Sequence, np.ndarray)):
        msg = f"must be a table of rows [command, thrust N, current A], got {type(rows).__name__}"
        raise ConfigurationError(msg)
    count = len(rows)
    if count < MIN_CURVE_ROWS:
        msg = f"has {count} row(s), at least {MIN_CURVE_ROWS} are needed"
        raise ConfigurationError(msg)
    if count > MAX_CURVE_ROWS:
        msg = f"has {count} rows, at most {MAX_CURVE_ROWS} are allowed"
        raise ConfigurationError(msg)
    parsed = []
    for i, row in enumerate(rows, start=1):
        if isinstance(row, (str, bytes)) or not isinstance(row, (Sequence, np.ndarray)):
            msg = f"row {i}: {row!r} is not a row [command, thrust N, current A]"
            raise ConfigurationError(msg)
        if len(row) != len(_COLUMNS):
            msg = f"row {i}: has {len(row)} entries, expected 3 (command, thrust N, current A)"
            raise ConfigurationError(msg)
        parsed.append(tuple(_row_entry(i, n, v) for n, v in zip(_COLUMNS, row, strict=True)))
    return tuple(parsed)


def _check_shape(rows: tuple[tuple[float, float, float], ...]) -> tuple[int, int]:
    """The 0-based first and last rows of the zero interval, after the table's checks."""
    for i in range(1, len(rows)):
        if not rows[i][0] > rows[i - 1][0]:
            msg = (
                f"row {i + 1}: command {rows[i][0]!r} is not greater than row {i}'s "
                f"{rows[i - 1][0]!r} (commands must increase strictly)"
            )
            raise ConfigurationError(msg)
    zeros = [i for i, row in enumerate(rows) if row[1] == 0.0]
    if not zeros:
        msg = (
            "no row has thrust exactly 0: a curve is zero over one interval of commands "
            "(its deadband, one row or more) containing the neutral command"
        )
        raise ConfigurationError(msg)
    first = zeros[0]
    for a, b in zip(zeros, zeros[1:], strict=False):
        if b != a + 1:
            msg = (
                f"row {b + 1}: thrust 0 starts a second zero interval (the first ends at row "
                f"{a + 1}); a curve is zero over one interval only"
            )
            raise ConfigurationError(msg)
    last = zeros[-1]
    for i in range(1, len(rows)):
        if rows[i][1] < rows[i - 1][1]:
            msg = (
                f"row {i + 1}: thrust {rows[i][1]!r} N is below row {i}'s {rows[i - 1][1]!r} N "
                "(thrust must not decrease as the command increases)"
            )
            raise ConfigurationError(msg)
    if first == 0:
        msg = "row 1: thrust is 0 at the lowest command: a curve must reach reverse thrust (< 0)"
        raise ConfigurationError(msg)
    if last == len(rows) - 1:
        msg = (
            f"row {len(rows)}: thrust is 0 at the highest command: a curve must reach "
            "forward thrust (> 0)"
        )
        raise ConfigurationError(msg)
    return first, last


def _frozen(values: Sequence[float]) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class ThrusterCurve:
    """A measured thruster curve: a validated table of (command, thrust N, current A).

    Parameters
    ----------
    rows : sequence of (command, thrust, current)
        At least :data:`MIN_CURVE_ROWS` and at most :data:`MAX_CURVE_ROWS` rows of finite
        numbers; commands strictly increasing; thrust (N) non-decreasing, below zero at the
        first row, above zero at the last, and exactly zero over one run of consecutive
        rows (the deadband; one row is a curve without deadband); current (A) >= 0.
    neutral : float, optional
        The neutral command (the ESC's stop: 1500 us for PWM, 0 for a normalised command),
        which the inverse gives for a thrust of exactly 0. It must lie in the zero
        interval. Default: the midpoint of the zero interval (1500 us for ``t200_16v``).

    Raises
    ------
    ConfigurationError
        Naming the row (1-based) and what is wrong with it, e.g. ``row 3: command 1140.0 is
        not greater than row 2's 1180.0 ...``; a caller prefixes the thruster.

    Notes
    -----
    Between rows the maps interpolate linearly; a command outside the table is clipped to
    its ends, so the thrust range is ``[F(min command), F(max command)]`` (the first and
    last rows' thrust). Equality compares the rows and the neutral command.
    """

    rows: tuple[tuple[float, float, float], ...]
    neutral: float | None = None
    commands: np.ndarray = field(init=False, repr=False, compare=False)
    """Commands of the rows, shape (rows,), read-only."""
    thrusts: np.ndarray = field(init=False, repr=False, compare=False)
    """Thrust of the rows (N), shape (rows,), read-only."""
    currents: np.ndarray = field(init=False, repr=False, compare=False)
    """Current of the rows (A), shape (rows,), read-only."""
    _fast: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        rows = _parse_rows(self.rows)
        first, last = _check_shape(rows)
        low, high = rows[first][0], rows[last][0]
        if self.neutral is None:
            neutral = low + (high - low) / 2.0
        else:
            neutral = self.neutral
            if isinstance(neutral, bool) or not isinstance(neutral, Real):
                msg = f"neutral command {neutral!r} is not a number"
                raise ConfigurationError(msg)
            neutral = float(neutral) + 0.0
            if not low <= neutral <= high:
                msg = (
                    f"neutral command {neutral!r} lies outside the zero interval, rows "
                    f"{first + 1}-{last + 1} (commands {low!r} to {high!r})"
                )
                raise ConfigurationError(msg)
        object.__setattr__(self, "rows", rows)
        object.__setattr__(self, "neutral", neutral)
        c, t, i = (list(col) for col in zip(*rows, strict=True))
        object.__setattr__(self, "commands", _frozen(c))
        object.__setattr__(self, "thrusts", _frozen(t))
        object.__setattr__(self, "currents", _frozen(i))
        dc = [b - a for a, b in zip(c, c[1:], strict=False)]
        dt = [b - a for a, b in zip(t, t[1:], strict=False)]
        di = [b - a for a, b in zip(i, i[1:], strict=False)]
        # The inverse's two sides: the reverse rows up to the zero interval's first row,
        # the forward rows from its last row on (each includes its zero row).
        fast = (c, t, i, dc, dt, di, first, last)
        object.__setattr__(self, "_fast", fast)

    # -- what the curve is ----------------------------------------------------------

    @property
    def thrust_range(self) -> tuple[float, float]:
        """``(F(min command), F(max command))`` (N): the box the allocators may use."""
        return self.rows[0][1], self.rows[-1][1]

    @property
    def command_range(self) -> tuple[float, float]:
        """``(min command, max command)``: the table's ends, where commands are clipped."""
        return self.rows[0][0], self.rows[-1][0]

    @property
    def deadband(self) -> tuple[float, float]:
        """The commands at the ends of the zero interval (``(1472.0, 1528.0)`` for T200)."""
        first, last = self._fast[6], self._fast[7]
        return self.rows[first][0], self.rows[last][0]

    @property
    def asymmetry(self) -> float:
        """``F(max) / |F(min)| - 1``: how much stronger forward is than reverse (0.29 for
        ``t200_16v``; negative when reverse is the stronger side)."""
        low, high = self.thrust_range
        return high / -low - 1.0

    # -- forward maps ---------------------------------------------------------------

    def thrust(self, command: Any) -> Any:
        """Thrust (N) at ``command``: a float for a number, else an array of its shape."""
        if isinstance(command, (float, int)) and not isinstance(command, bool):
            return self._forward_scalar(float(command), self._fast[1], self._fast[4])
        return self._forward_array(command, self.thrusts)

    def current(self, command: Any) -> Any:
        """Motor current (A) at ``command``: a float for a number, else an array."""
        if isinstance(command, (float, int)) and not isinstance(command, bool):
            return self._forward_scalar(float(command), self._fast[2], self._fast[5])
        return self._forward_array(command, self.currents)

    def slope(self, command: float) -> float:
        """``dF/dcommand`` (N per command unit) of the segment that holds ``command``.

        The segment ``c_k <= command < c_k+1``; at the last row and beyond the table, 0
        (clipped); below the first row, 0. Zero inside the deadband.
        """
        c, t, _, dc, dt, *_ = self._fast
        if not c[0] <= command < c[-1]:
            return 0.0
        k = bisect_right(c, command) - 1
        return dt[k] / dc[k]

    def _forward_scalar(self, command: float, y: list, dy: list) -> float:
        c, dc = self._fast[0], self._fast[3]
        if command <= c[0]:
            return y[0]
        if command >= c[-1]:
            return y[-1]
        if command != command:  # NaN in, NaN out
            return command
        k = bisect_right(c, command) - 1
        return y[k] + dy[k] * ((command - c[k]) / dc[k])

    def _forward_array(self, command: Any, y: np.ndarray) -> np.ndarray:
        cmd = np.asarray(command, dtype=float)
        c = self.commands
        inside = np.clip(cmd, c[0], c[-1])
        k = np.clip(np.searchsorted(c, inside, side="right") - 1, 0, c.size - 2)
        value = y[k] + (y[k + 1] - y[k]) * ((inside - c[k]) / (c[k + 1] - c[k]))
        return np.where(inside >= c[-1], y[-1], value)

    # -- the inverse ----------------------------------------------------------------

    def command(self, thrust: Any) -> Any:
        """The command that gives ``thrust`` (N), with deadband compensation.

        ``F > 0``: the smallest command with ``curve(command) = F``; ``F < 0``: the
        largest; ``F == 0``: the neutral command; ``F`` beyond the range: the end command
        on its side. NaN gives NaN. A float for a number, else an array of its shape.

        Between rows ``(c0, t0)`` and ``(c1, t1)`` with ``t0 < F <= t1`` (forward) or
        ``t0 <= F < t1`` (reverse) the command is ``c0 + (c1 - c0) * ((F - t0) / (t1 -
        t0))``, kept at most ``c1`` against rounding, so that a command for a non-zero
        thrust never lies strictly inside the deadband; at a row's thrust the row's
        command is returned exactly.
        """
        if isinstance(thrust, (float, int)) and not isinstance(thrust, bool):
            return self._inverse_scalar(float(thrust))
        return self._inverse_array(thrust)

    def _inverse_scalar(self, force: float) -> float:
        c, t, _, dc, dt, _, first, last = self._fast
        if force > 0.0:
            if force > t[-1]:
                return c[-1]
            k = bisect_left(t, force, last)  # t[k-1] < force <= t[k], k > last
            if t[k] == force:
                return c[k]
            k -= 1
            return min(c[k] + dc[k] * ((force - t[k]) / dt[k]), c[k + 1])
        if force < 0.0:
            if force < t[0]:
                return c[0]
            k = bisect_right(t, force, 0, first) - 1  # t[k] <= force < t[k+1], k < first
            if t[k] == force:
                return c[k]
            return min(c[k] + dc[k] * ((force - t[k]) / dt[k]), c[k + 1])
        if force == 0.0:
            return self.neutral
        return force  # NaN

    def _inverse_array(self, thrust: Any) -> np.ndarray:
        force = np.asarray(thrust, dtype=float)
        c, t = self.commands, self.thrusts
        first, last = self._fast[6], self._fast[7]
        out = np.full(force.shape, self.neutral)
        pos = force > 0.0
        if pos.any():
            f = np.minimum(force[pos], t[-1])
            k = np.searchsorted(t[last:], f, side="left") + last
            j = k - 1
            value = np.minimum(c[j] + (c[k] - c[j]) * ((f - t[j]) / (t[k] - t[j])), c[k])
            value = np.where(t[k] == f, c[k], value)
            out[pos] = np.where(force[pos] > t[-1], c[-1], value)
        neg = force < 0.0
        if neg.any():
            f = np.maximum(force[neg], t[0])
            k = np.searchsorted(t[: first + 1], f, side="right") - 1
            j = k + 1
            value = np.minimum(c[k] + (c[j] - c[k]) * ((f - t[k]) / (t[j] - t[k])), c[j])
            value = np.where(t[k] == f, c[k], value)
            out[neg] = np.where(force[neg] < t[0], c[0], value)
        return np.where(np.isnan(force), np.nan, out)

    # -- variants -------------------------------------------------------------------

    def scaled(self, factor: float) -> ThrusterCurve:
        """This curve with every thrust multiplied by ``factor`` (a sagging battery).

        The commands, the current column and the neutral command are kept: the plant's
        ``thrust_scale`` models a thruster that pushes less at the same command while the
        controller's belief (its own curve) does not change.

        Raises
        ------
        ConfigurationError
            If ``factor`` is not a finite number > 0, or the scaled table is invalid.
        """
        if isinstance(factor, bool) or not isinstance(factor, Real):
            msg = f"thrust scale {factor!r} is not a number"
            raise ConfigurationError(msg)
        if not (math.isfinite(factor) and factor > 0.0):
            msg = f"thrust scale must be a finite number > 0, got {float(factor)!r}"
            raise ConfigurationError(msg)
        rows = tuple((c, t * float(factor), i) for c, t, i in self.rows)
        return ThrusterCurve(rows, self.neutral)


def curve_thrusts(curves: Sequence[ThrusterCurve], commands: Sequence[float]) -> np.ndarray:
    """Thrust (N) of thruster k at ``commands[k]``, each on its own curve, shape (n,)."""
    return np.array([cv.thrust(float(u)) for cv, u in zip(curves, commands, strict=True)])


def curve_currents(curves: Sequence[ThrusterCurve], commands: Sequence[float]) -> np.ndarray:
    """Current (A) of thruster k at ``commands[k]``, each on its own curve, shape (n,)."""
    return np.array([cv.current(float(u)) for cv, u in zip(curves, commands, strict=True)])


def curve_commands(curves: Sequence[ThrusterCurve], thrusts: Sequence[float]) -> np.ndarray:
    """The command of thruster k for ``thrusts[k]`` (N) on its curve, shape (n,).

    A loop of the scalar inverse (a bisection on precomputed lists), faster than numpy's
    per-call overhead for n of the order of 10; the controller's per-step path is
    :func:`command_map`, the same numbers without the per-call dispatch.
    """
    return np.array([cv.command(float(f)) for cv, f in zip(curves, thrusts, strict=True)])


def command_map(curves: Sequence[ThrusterCurve]):
    """``f(thrusts) -> commands``: every thruster's inverse in one call, on plain floats.

    ``thrusts`` is a sequence of ``n`` floats (N), the result a list of ``n`` commands,
    thruster k's by its own curve: exactly :meth:`ThrusterCurve.command` of each (the
    same arithmetic on the same floats, tested bit for bit). The controller's per-step
    path for a vehicle on curves: the curves' rows are unrolled into a comparison tree
    per thruster (:func:`command_map_source`, float literals only), so a step pays a
    few comparisons and one interpolation per thruster, no call, lookup or bisection.
    """
    namespace: dict[str, Any] = {}
    exec(compile(command_map_source(curves), "<thruster curve inverse>", "exec"), namespace)
    return namespace["commands"]


def command_map_source(curves: Sequence[ThrusterCurve]) -> str:
    """The Python source of :func:`command_map`'s function ``commands``.

    Built from the curves' validated finite numbers (``repr`` of floats, which reads
    back exactly) and integer indices; no name or text of a vehicle file enters it.
    """
    n = len(curves)
    names = [f"f{k}" for k in range(n)]
    lines = ["def commands(thrusts):"]
    lines.append(f"    ({''.join(name + ', ' for name in names)}) = thrusts")
    for k, curve in enumerate(curves):
        lines.extend(_inverse_lines(curve, names[k], f"u{k}", "    "))
    lines.append(f"    return [{', '.join(f'u{k}' for k in range(n))}]")
    return "\n".join(lines) + "\n"


def _inverse_lines(curve: ThrusterCurve, f: str, out: str, indent: str) -> list[str]:
    """:meth:`ThrusterCurve._inverse_scalar` of ``f`` into ``out``, unrolled."""
    c, t, *_, first, last = curve._fast
    lines = [
        f"{indent}if {f} > 0.0:",
        f"{indent}    if {f} > {t[-1]!r}:",
        f"{indent}        {out} = {c[-1]!r}",
        f"{indent}    else:",
    ]
    # t[last] is 0 < f <= t[-1]: the smallest k > last with t[k] >= f (bisect_left)
    _forward_tree(lines, curve, f, out, last + 1, len(t) - 1, indent + "        ")
    lines += [
        f"{indent}elif {f} < 0.0:",
        f"{indent}    if {f} < {t[0]!r}:",
        f"{indent}        {out} = {c[0]!r}",
        f"{indent}    else:",
    ]
    # t[0] <= f < 0 = t[first]: the largest k < first with t[k] <= f (bisect_right - 1)
    _reverse_tree(lines, curve, f, out, 0, first - 1, indent + "        ")
    lines += [
        f"{indent}elif {f} == 0.0:",
        f"{indent}    {out} = {curve.neutral!r}",
        f"{indent}else:",
        f"{indent}    {out} = {f}",  # NaN
    ]
    return lines


def _segment_lines(curve, f, out, k, row, indent) -> list[str]:
    """At a row's thrust its command, else the interpolation on segment ``k`` kept at
    most ``c[k + 1]`` (``min(x, b)`` written as ``b if b < x else x``, the same)."""
    c, t, _, dc, dt, *_ = curve._fast
    value = f"{c[k]!r} + {dc[k]!r} * (({f} - {t[k]!r}) / {dt[k]!r})"
    cap = repr(c[k + 1])
    return [
        f"{indent}if {f} == {t[row]!r}:",
        f"{indent}    {out} = {c[row]!r}",
        f"{indent}else:",
        f"{indent}    x = {value}",
        f"{indent}    {out} = {cap} if {cap} < x else x",
    ]


def _forward_tree(lines, curve, f, out, lo, hi, indent) -> None:
    t = curve._fast[1]
    if lo == hi:  # t[lo - 1] < f <= t[lo]
        lines.extend(_segment_lines(curve, f, out, lo - 1, lo, indent))
        return
    mid = (lo + hi) // 2
    lines.append(f"{indent}if {f} <= {t[mid]!r}:")
    _forward_tree(lines, curve, f, out, lo, mid, indent + "    ")
    lines.append(f"{indent}else:")
    _forward_tree(lines, curve, f, out, mid + 1, hi, indent + "    ")


def _reverse_tree(lines, curve, f, out, lo, hi, indent) -> None:
    t = curve._fast[1]
    if lo == hi:  # t[lo] <= f < t[lo + 1]
        lines.extend(_segment_lines(curve, f, out, lo, lo, indent))
        return
    mid = (lo + hi + 1) // 2
    lines.append(f"{indent}if {f} >= {t[mid]!r}:")
    _reverse_tree(lines, curve, f, out, mid, hi, indent + "    ")
    lines.append(f"{indent}else:")
    _reverse_tree(lines, curve, f, out, lo, mid - 1, indent + "    ")


def slew_limit(previous: float, target: float, slew: float, h: float) -> float:
    """``target``, moved at most ``slew * h`` from ``previous`` (the C ``slew_limit``).

    ``slew`` (N/s) <= 0 or NaN means no limit (a thruster without ``slew``); ``h`` (s) is
    the step.
    """
    if not slew > 0.0:
        return target
    step = slew * h
    delta = target - previous
    if delta > step:
        return previous + step
    if delta < -step:
        return previous - step
    return target
