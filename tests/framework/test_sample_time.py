"""Sample times and the integer-tick clock."""

from fractions import Fraction

import numpy as np
import pytest

from blockrc.errors import SampleTimeError
from blockrc.framework.sample_time import Periodic, TickClock, to_fraction


def test_float_periods_are_read_as_decimals():
    assert Periodic(0.1).period == Fraction(1, 10)
    assert Periodic(0.25, 0.05).offset == Fraction(1, 20)
    assert to_fraction("1/3") == Fraction(1, 3)


@pytest.mark.parametrize(
    "period, offset, match",
    [
        (0.0, 0, "period must be positive"),
        (-0.1, 0, "period must be positive"),
        (0.1, 0.1, r"offset must lie in \[0, period\)"),
        (0.1, 0.2, r"offset must lie in \[0, period\)"),
        (0.1, -0.01, r"offset must lie in \[0, period\)"),
        (float("nan"), 0, "must be finite"),
    ],
)
def test_bad_sample_times_are_named(period, offset, match):
    with pytest.raises(SampleTimeError, match=match):
        Periodic(period, offset)


def test_bad_sample_time_is_a_value_error():
    with pytest.raises(ValueError):
        Periodic(0)


def test_tick_is_gcd_of_periods_and_offsets():
    clock = TickClock([Periodic(0.1), Periodic(0.25, 0.05)])
    assert clock.tick == Fraction(1, 20)


def test_one_millisecond_fires_a_million_times_in_1000_s_exactly():
    clock = TickClock([Periodic(0.001)])
    ticks = np.arange(0, 10**6 + 1)
    # every instant is the correctly rounded k/1000: within half an ulp of k * 0.001's exact value
    times = np.array([clock.to_time(int(k)) for k in ticks[::997]])
    exact = [Fraction(int(k), 1000) for k in ticks[::997]]
    assert all(t == float(e) for t, e in zip(times, exact))
    # and as close to k * period as one float multiplication
    k = ticks[::997].astype(float)
    assert np.all(np.abs(times - k * 0.001) <= np.spacing(k * 0.001))
    # counting hits with integer arithmetic: exactly 10**6 + 1 in [0, 1000] s
    n, count = 0, 0
    last = clock.ticks_at_or_after(Fraction(1000))
    while n <= last:
        count += 1
        n = clock.next_hit(0, n + 1)
    assert count == 10**6 + 1
    assert clock.to_time(last) == 1000.0


def test_next_hit_with_offsets():
    clock = TickClock([Periodic(0.1), Periodic(0.25, 0.05)])
    hits = []
    n = 0
    while clock.to_time(n) <= 1.0:
        fired = [r for r in range(2) if clock.hits(r, n)]
        if fired:
            hits.append((clock.to_time(n), tuple(fired)))
        n += 1
    times1 = [t for t, f in hits if 1 in f]
    assert times1 == [0.05, 0.3, 0.55, 0.8]
    times0 = [t for t, f in hits if 0 in f]
    assert times0 == [k / 10 for k in range(11)]


PERIODIC_BLOCKS = {  # constructor of a periodic block, given its period and offset
    "ZeroOrderHold": lambda b, p, o: b.ZeroOrderHold("hold", p, o),
    "UnitDelay": lambda b, p, o: b.UnitDelay("hold", p, o),
    "Delay": lambda b, p, o: b.Delay("hold", 3, p, o),
    "FIR": lambda b, p, o: b.FIR("hold", [0.5, 0.5], p, o),
    "Enable": lambda b, p, o: b.Enable("hold", p, 0.0, o),
    "InternalModel": lambda b, p, o: b.InternalModel("hold", 4, p, o),
    "SequenceSource": lambda b, p, o: b.SequenceSource("hold", [1.0, 2.0], p, o),
    "DiscreteStateSpace": lambda b, p, o: b.DiscreteStateSpace("hold", 0.5, 1.0, 1.0, 0.0, period_s=p, offset_s=o),
    "PythonFunction": lambda b, p, o: b.PythonFunction("hold", lambda t, u: u, period_s=p, offset_s=o),
}


@pytest.mark.parametrize("kind", sorted(PERIODIC_BLOCKS))
@pytest.mark.parametrize("period, offset", [(0.0, 0), (0.1, 0.5), ("soon", 0), (float("inf"), 0)])
def test_a_bad_sample_time_names_its_block(kind, period, offset):
    import blockrc.blocks as blocks

    with pytest.raises(SampleTimeError) as info:
        PERIODIC_BLOCKS[kind](blocks, period, offset)
    assert info.value.context["block"] == "hold"
    assert list(info.value.context)[0] == "block"  # named first
    assert str(info.value).splitlines()[1] == "  block: hold"


def test_a_time_beyond_the_float_range_is_refused():
    for value in (10**400, -10**400, "1e400", Fraction(10**400, 3)):
        with pytest.raises(SampleTimeError, match="must be finite"):
            to_fraction(value, "period")
    assert to_fraction(10**300) == 10**300
