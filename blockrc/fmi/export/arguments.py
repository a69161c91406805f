"""Checking the arguments of ``export_fmu`` before anything is generated or compiled.

Every check raises a :class:`~blockrc.errors.ParameterError` naming the
argument, what was expected and what was found. The output path is checked as
well: it must end in ``.fmu``, must not be a directory, and no regular file may
stand where one of its folders should be (nothing is written then).
"""

from __future__ import annotations

import math
import numbers
import os
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

from ...errors import ParameterError
from ...framework.diagram import Diagram, DiagramBuilder
from ...simulation.options import SimulationOptions
from .codegen import SolverSettings
from .validation import ValidationSpec


def output_path(path: Any) -> Path:
    """``path`` as the ``.fmu`` file to write, or a ParameterError saying why it cannot be.

    Examples
    --------
    >>> output_path("out/arm.fmu")
    PosixPath('out/arm.fmu')
    """
    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes):
        raise ParameterError("the output file must be a path", parameter="path", expected="str or pathlib.Path",
                             found=repr(path)[:80])
    path = Path(path)
    if path.suffix != ".fmu":
        raise ParameterError("the output file must end in .fmu", parameter="path", found=str(path))
    if path.is_dir():
        raise ParameterError("the output file is a directory", parameter="path", found=str(path),
                             hint=f"give the file to write, e.g. {path / path.name}, or remove the directory")
    for folder in path.parents:
        if folder.exists():
            if not folder.is_dir():
                raise ParameterError("the output file's folder is a regular file", parameter="path",
                                     found=str(path), expected=f"{folder} to be a folder")
            break
    return path


def check_export_arguments(
    diagram: Any, fmi_version: Any, fmi_type: Any, model_name: Any, parameters: Any, units: Any, solver: Any,
    options: Any, output_derivatives: Any, description: Any, stop_time_s: Any, step_size_s: Any, validate: Any,
    validation: Any,
) -> None:
    """Raise a ParameterError for the first argument of ``export_fmu`` (other than ``path``) that is wrong."""
    if isinstance(diagram, DiagramBuilder):
        raise ParameterError("export a built diagram", parameter="diagram", expected="a Diagram",
                             found="a DiagramBuilder", hint="call builder.build() first")
    if not isinstance(diagram, Diagram):
        raise ParameterError("only a diagram can be exported", parameter="diagram", expected="a Diagram",
                             found=type(diagram).__name__)
    if isinstance(fmi_version, bool) or not isinstance(fmi_version, numbers.Integral) or fmi_version not in (2, 3):
        raise ParameterError("unsupported FMI version", parameter="fmi_version", expected="2 or 3",
                             found=repr(fmi_version)[:80])
    if not isinstance(fmi_type, str) or fmi_type not in ("me", "cs", "both"):
        raise ParameterError("unknown FMU type", parameter="fmi_type", expected="'me', 'cs' or 'both'",
                             found=repr(fmi_type)[:80])
    if model_name is not None and (not isinstance(model_name, str) or not model_name.strip()):
        raise ParameterError("the model name must be a non-empty str", parameter="model_name",
                             found=repr(model_name)[:80])
    _strings(parameters, "parameters", "block parameter names such as ['arm.J']")
    if units is not None and (not isinstance(units, Mapping)
                              or not all(isinstance(k, str) and isinstance(v, str) for k, v in units.items())):
        raise ParameterError("units must map port or parameter names to unit names", parameter="units",
                             expected="a dict such as {'tau': 'N.m'}", found=repr(units)[:80])
    _instance(solver, SolverSettings, "solver")
    if solver is not None:
        _check_solver(solver)
    _instance(options, SimulationOptions, "options")
    _flag(output_derivatives, "output_derivatives")
    if not isinstance(description, str):
        raise ParameterError("the description must be a str", parameter="description", found=repr(description)[:80])
    _positive(stop_time_s, "stop_time_s")
    _positive(step_size_s, "step_size_s")
    _flag(validate, "validate")
    _instance(validation, ValidationSpec, "validation")


def _strings(value: Any, name: str, expected: str) -> None:
    if isinstance(value, str) or not isinstance(value, Sequence) or not all(isinstance(v, str) for v in value):
        raise ParameterError(f"{name} must be a list of names", parameter=name, expected=expected,
                             found=repr(value)[:80])


def _instance(value: Any, kind: type, name: str) -> None:
    if value is not None and not isinstance(value, kind):
        raise ParameterError(f"{name} must be a {kind.__name__}", parameter=name,
                             expected=f"{kind.__name__}(...) or None", found=repr(value)[:80])


def _flag(value: Any, name: str) -> None:
    if not isinstance(value, bool):
        raise ParameterError(f"{name} must be True or False", parameter=name, found=repr(value)[:80])


def _is_positive(value: Any) -> bool:
    """A finite real number > 0 (``bool`` is not one; nor is an int beyond the float range)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return False
    try:
        number = float(value)
        return math.isfinite(number) and number > 0
    except OverflowError:
        return False


def _positive(value: Any, name: str) -> None:
    if not _is_positive(value):
        raise ParameterError(f"{name} must be a positive number of seconds", parameter=name,
                             expected="a finite number > 0 [s]", found=repr(value)[:80])


def _check_solver(solver: SolverSettings) -> None:
    if solver.method not in ("dopri5", "rk4"):
        raise ParameterError("unknown solver", parameter="solver.method", expected="'dopri5' or 'rk4'",
                             found=repr(solver.method)[:80])
    for field in ("rtol", "atol", "fixed_step_s"):
        value: Optional[Any] = getattr(solver, field)
        if not _is_positive(value):
            raise ParameterError(f"solver.{field} must be positive", parameter=f"solver.{field}",
                                 expected="a finite number > 0", found=repr(value)[:80])
