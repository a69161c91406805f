"""The table of a sweep's results: rows from the store, aggregated, exported as CSV or JSON.

A row is the cell's parameters followed by its metrics. Aggregating "over"
some parameters (the random draws ``seed``, say) groups the rows that agree on
all other parameters and keeps, per numeric metric, the maximum (or minimum,
or mean) over the group, plus ``count``, the group's size. That is the Fig. 9
table: ``max_error`` and ``via_error`` as the maximum over 5 draws per
``(scheme, gamma, T)``.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Iterable, Optional, Sequence, Union

from ..errors import ParameterError
from .store import ResultStore

AGGREGATES = ("max", "min", "mean")


def result_rows(store: ResultStore) -> list[dict[str, Any]]:
    """Every done cell as one flat row: parameters, then metrics, ordered by the parameters."""
    rows = [{**r.params, **(r.metrics or {})} for r in store.rows("done")]
    names = _parameter_names(store)
    return sorted(rows, key=lambda row: tuple(_sort_key(row.get(n)) for n in names))


def _parameter_names(store: ResultStore) -> list[str]:
    names: list[str] = []
    for r in store.rows("done"):
        for n in r.params:
            if n not in names:
                names.append(n)
    return names


def _sort_key(value: Any) -> tuple[int, Any]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return (0, value)
    return (1, str(value))


def aggregate(rows: Iterable[dict[str, Any]], over: Sequence[str], how: str = "max",
              parameters: Optional[Sequence[str]] = None) -> list[dict[str, Any]]:
    """Rows grouped by every parameter except ``over``, numeric metrics reduced by ``how``.

    Parameters
    ----------
    rows : iterable of dict
        Flat rows (:func:`result_rows`).
    over : sequence of str
        The parameters aggregated away (e.g. ``["seed"]``).
    how : {"max", "min", "mean"}
        The reduction of each numeric metric. Non-numeric metrics (lists) are dropped.
    parameters : sequence of str, optional
        The parameter names (every other key is a metric); default ``over``
        only. :func:`export_table` passes the store's parameter names.

    Examples
    --------
    >>> rows = [{"T": 0.5, "seed": s, "e": e} for s, e in enumerate([1.0, 3.0, 2.0])]
    >>> aggregate(rows, over=["seed"], parameters=["T", "seed"])
    [{'T': 0.5, 'e': 3.0, 'count': 3}]
    """
    if how not in AGGREGATES:
        raise ParameterError("unknown aggregate", parameter="how", expected=f"one of {list(AGGREGATES)}", found=repr(how))
    rows = list(rows)
    parameters = list(parameters) if parameters is not None else list(over)
    missing = [o for o in over if rows and o not in rows[0]]
    if missing:
        raise ParameterError("cannot aggregate over a parameter the sweep does not have", parameter=missing[0],
                             expected=f"one of {parameters}")
    keys = [p for p in parameters if p not in over]
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row.get(k) for k in keys), []).append(row)
    out = []
    for key, members in groups.items():
        agg: dict[str, Any] = dict(zip(keys, key))
        metric_names = [n for n in members[0] if n not in parameters]
        for name in metric_names:
            values = [m.get(name) for m in members]
            numbers = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
            if len(numbers) == len(values):
                agg[name] = _reduce(numbers, how)
        agg["count"] = len(members)
        out.append(agg)
    return out


def _reduce(values: list[float], how: str) -> float:
    if how == "max":
        return max(values)
    if how == "min":
        return min(values)
    return math.fsum(values) / len(values)


def export_table(store: ResultStore, path: Union[str, Path], over: Sequence[str] = (), how: str = "max") -> Path:
    """Write the store's table (aggregated over ``over`` if given) as CSV or JSON.

    The format follows the suffix: ``.csv`` (one column per parameter and
    metric; list values as JSON text) or ``.json`` (``{"rows": [...]}``).
    """
    path = Path(path)
    if path.suffix.lower() not in (".csv", ".json"):
        raise ParameterError("the table is written as .csv or .json", parameter="export", found=str(path))
    rows = result_rows(store)
    if over:
        rows = aggregate(rows, over, how, parameters=_parameter_names(store))
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".json":
        path.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
        return path
    columns: list[str] = []
    for row in rows:
        columns += [c for c in row if c not in columns]
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell_text(row.get(c)) for c in columns])
    return path


def _cell_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value)
    return str(value)
