"""Sample-time types and exact rational time.

Sample times are named types, never an overloaded float:

* :class:`Continuous` -- evaluated at every solver step (continuous states, algebra);
* :class:`Periodic` -- hits at ``offset + k * period``, ``k = 0, 1, ...``;
* :class:`Inherited` -- takes its timing from its inputs (evaluated like algebra);
* :class:`ConstantSampleTime` -- evaluated once (named so that it does not clash
  with the :class:`~blockrc.blocks.Constant` block; ``Constant`` is its deprecated name).

Periods and offsets are stored as :class:`fractions.Fraction`. A float such as
``0.1`` is read through its shortest decimal representation (``Fraction("0.1")``
is exactly 1/10), so ``Periodic(0.1)`` means one tenth of a second, not the nearest
binary double. The scheduler converts exact rational instants to float once, by a
single correctly rounded division, so no error accumulates over millions of ticks.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from fractions import Fraction
from math import gcd
from typing import Any, Iterable, Union

from ..deprecation import warn_deprecated
from ..errors import SampleTimeError

TimeLike = Union[int, float, str, Fraction]


def to_fraction(value: TimeLike, what: str = "time") -> Fraction:
    """Convert a time given as int, float, decimal string or Fraction to a Fraction.

    Floats are read through ``repr`` (the shortest decimal that round-trips), so
    ``to_fraction(0.1) == Fraction(1, 10)``. A time beyond the float range (such
    as ``10**400``) is refused: the scheduler converts instants to float.
    """
    fraction = _exact(value, what)
    if abs(fraction) > _FLOAT_MAX:
        raise SampleTimeError(f"{what} must be finite", expected=f"|{what}| <= {sys.float_info.max:g} s",
                              found=repr(value)[:40])
    return fraction


_FLOAT_MAX = Fraction(sys.float_info.max)


def _exact(value: TimeLike, what: str) -> Fraction:
    if isinstance(value, Fraction):
        return value
    if isinstance(value, bool):
        raise SampleTimeError(f"{what} must be a number", expected="int, float, str or Fraction", found=repr(value))
    if isinstance(value, int):
        return Fraction(value)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise SampleTimeError(f"{what} must be finite", found=value)
        return Fraction(repr(value))
    if isinstance(value, str):
        try:
            return Fraction(value)
        except ValueError as exc:
            raise SampleTimeError(f"{what} is not a number", found=repr(value)) from exc
    try:  # numpy scalars and the like
        return _exact(float(value), what)
    except (TypeError, ValueError, OverflowError) as exc:
        raise SampleTimeError(f"{what} must be a number", found=repr(value)[:80]) from exc


@dataclass(frozen=True)
class Continuous:
    """Continuous time: the block is evaluated at every solver step."""

    def __str__(self) -> str:
        return "continuous"


@dataclass(frozen=True)
class Inherited:
    """The block has no timing of its own; it is algebra on its inputs."""

    def __str__(self) -> str:
        return "inherited"


@dataclass(frozen=True)
class ConstantSampleTime:
    """The block's outputs never change during a run."""

    def __str__(self) -> str:
        return "constant"


@dataclass(frozen=True, init=False)
class Periodic:
    """Periodic sample time: hits at ``offset_s + k * period_s`` for k = 0, 1, ...

    Parameters
    ----------
    period_s : int, float, str or Fraction
        Sample period in seconds, > 0.
    offset_s : int, float, str or Fraction, optional
        First hit in seconds, ``0 <= offset_s < period_s``. Default 0.
    """

    period: Fraction
    offset: Fraction

    def __init__(self, period_s: TimeLike, offset_s: TimeLike = 0) -> None:
        period = to_fraction(period_s, "period")
        offset = to_fraction(offset_s, "offset")
        if period <= 0:
            raise SampleTimeError(
                "sample period must be positive",
                expected="period > 0",
                found=f"period = {float(period)!r}",
            )
        if not 0 <= offset < period:
            raise SampleTimeError(
                "sample offset must lie in [0, period)",
                expected=f"0 <= offset < {float(period)!r}",
                found=f"offset = {float(offset)!r}",
            )
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "offset", offset)

    @property
    def period_s(self) -> float:
        """The period in seconds, as a float."""
        return float(self.period)

    @property
    def offset_s(self) -> float:
        """The offset in seconds, as a float."""
        return float(self.offset)

    def __str__(self) -> str:
        if self.offset:
            return f"periodic({self.period}, offset {self.offset})"
        return f"periodic({self.period})"


SampleTime = Union[Continuous, Periodic, Inherited, ConstantSampleTime]


def _lcm(a: int, b: int) -> int:
    return a // gcd(a, b) * b


class TickClock:
    """Integer-tick view of a set of periodic sample times.

    The tick is the largest rational that divides every period and offset, so every
    sample instant is an integer number of ticks and the float instant is one
    correctly rounded division ``(n * num) / den``.

    Parameters
    ----------
    rates : iterable of Periodic
        The distinct periodic sample times of a diagram.
    """

    def __init__(self, rates: Iterable[Periodic]) -> None:
        self.rates: tuple[Periodic, ...] = tuple(dict.fromkeys(rates))
        values = [r.period for r in self.rates] + [r.offset for r in self.rates if r.offset]
        if values:
            den = 1
            for v in values:
                den = _lcm(den, v.denominator)
            num = 0
            for v in values:
                num = gcd(num, v.numerator * (den // v.denominator))
            self.tick = Fraction(num, den)
        else:
            self.tick = Fraction(1)
        self._period_ticks = [int(r.period / self.tick) for r in self.rates]
        self._offset_ticks = [int(r.offset / self.tick) for r in self.rates]

    def to_time(self, ticks: int) -> float:
        """The float instant of an integer tick count, correctly rounded."""
        return (ticks * self.tick.numerator) / self.tick.denominator

    def ticks_at_or_after(self, time: Fraction) -> int:
        """The smallest tick count whose instant is >= ``time``."""
        q = time / self.tick
        n = q.numerator // q.denominator
        return n if n == q else n + 1

    def next_hit(self, rate_index: int, ticks: int) -> int:
        """First hit of rate ``rate_index`` at or after tick ``ticks``."""
        p, o = self._period_ticks[rate_index], self._offset_ticks[rate_index]
        if ticks <= o:
            return o
        k = -((o - ticks) // p)  # ceil((ticks - o) / p)
        return o + k * p

    def hits(self, rate_index: int, ticks: int) -> bool:
        """Whether rate ``rate_index`` hits at tick ``ticks``."""
        p, o = self._period_ticks[rate_index], self._offset_ticks[rate_index]
        return ticks >= o and (ticks - o) % p == 0


def __getattr__(name: str) -> Any:
    if name == "Constant":
        warn_deprecated("blockrc.framework.sample_time.Constant", "blockrc.framework.sample_time.ConstantSampleTime")
        return ConstantSampleTime
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
