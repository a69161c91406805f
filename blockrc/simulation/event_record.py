"""Records of the events of a run (``result.events``)."""

from __future__ import annotations

from typing import Any, Optional


class Event(float):
    """One processed event: compares and sorts as its time [s].

    Attributes
    ----------
    kind : {"sample", "time", "state"}
        A sample instant (periodic blocks hit), a block's time event, or a located
        zero crossing of a witness.
    block : str or None
        Full path of the block (None for a sample instant).
    name : str or None
        The witness or time event's name.

    Examples
    --------
    >>> e = Event(0.5, "state", "top/ball", "impact")
    >>> e == 0.5, e.kind, e.block
    (True, 'state', 'top/ball')
    """

    # a sample instant (the most frequent record) keeps these class defaults and sets nothing
    kind: str = "sample"
    block: Optional[str] = None
    name: Optional[str] = None

    def __new__(cls, time: float, kind: str = "sample", block: Optional[str] = None, name: Optional[str] = None) -> "Event":
        obj = super().__new__(cls, time)
        if kind != "sample" or block is not None or name is not None:
            obj.kind, obj.block, obj.name = kind, block, name
        return obj

    @property
    def time(self) -> float:
        """The event instant [s]."""
        return float(self)

    def __reduce__(self) -> tuple[Any, ...]:
        return (Event, (float(self), self.kind, self.block, self.name))

    def __repr__(self) -> str:
        where = f", {self.block!r}, {self.name!r}" if self.block else ""
        return f"Event({float(self)!r}, {self.kind!r}{where})"


def sample_event(time: float) -> Event:
    """The record of a sample instant at ``time`` (``Event(time)``, made without the keyword handling)."""
    return _new_float(Event, time)


_new_float = float.__new__

__all__ = ["Event", "sample_event"]
