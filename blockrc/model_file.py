"""Model files: Python files that build a diagram, and their options.

One module loads model files for every command and for the sweeps
(:class:`blockrc.sweep.ModelFileTarget`); it sits below both.

A *model file* is a Python file that defines

``build(**options) -> Diagram``
    Returns the built diagram. Each keyword parameter of ``build`` is a *model
    option* that can be set on the command line after the model file:
    ``--name value`` or ``--name=value`` (dashes in the option name become
    underscores: ``--plant-file x`` sets ``plant_file``). The string is converted
    to the type of the parameter's default (``int``, ``float``, ``bool``, ``str``,
    :class:`pathlib.Path`), or to the parameter's annotation if it is one of
    these; otherwise ``build`` gets the string. ``--name`` with no value means
    ``True``. A ``build(**kwargs)`` accepts any option, as strings.

and optionally

``STOP_TIME``
    Default stop time [s] of ``blockrc simulate``.
``SIGNALS``
    Default signals to print and plot (names ``"path.port"`` or exported outputs).

Examples
--------
A model file ``models/tank.py``::

    from blockrc import DiagramBuilder, Constant, Integrator

    STOP_TIME = 5.0

    def build(inflow: float = 1.0):
        b = DiagramBuilder("tank")
        q = b.add(Constant("inflow", inflow))
        v = b.add(Integrator("volume"))
        b.connect(q.output("y"), v.input("u"))
        b.export_output(v.output("y"), "volume")
        return b.build()

``blockrc simulate models/tank.py --inflow 2.5`` calls ``build(inflow=2.5)``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import inspect
import sys
import typing
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Iterator, Optional, Sequence

from .errors import BlockrcError, ModelFileError, ModelOptionError
from .framework.diagram import Diagram, DiagramBuilder

_CONVERTIBLE = (bool, int, float, str, Path)
_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


@dataclass
class ModelFile:
    """A loaded model file.

    Attributes
    ----------
    path : Path
        The file, as given.
    module : ModuleType
        The executed module.
    build_function : callable
        Its ``build``.
    stop_time : float or None
        Its ``STOP_TIME``, if defined.
    signals : tuple of str
        Its ``SIGNALS``, if defined (else empty).
    """

    path: Path
    module: ModuleType
    build_function: Callable[..., Any]
    stop_time: Optional[float] = None
    signals: tuple[str, ...] = field(default_factory=tuple)

    @property
    def stem(self) -> str:
        """The file name without ``.py`` (names the default output folder)."""
        return self.path.stem

    def build(self, options: Optional[dict[str, Any]] = None) -> Diagram:
        """Call ``build(**options)`` and check that it returns a Diagram.

        Raises
        ------
        ModelFileError
            ``build`` raised a non-blockrc exception, called ``sys.exit()`` or
            returned something else.
        BlockrcError
            Raised by the diagram itself (unconnected input, algebraic loop, ...);
            the model file is added to its context.
        """
        options = options or {}
        try:
            with _model_folder_on_path(self.path):
                diagram = self.build_function(**options)
        except BlockrcError as exc:
            exc.context.setdefault("model", str(self.path))
            raise
        except SystemExit as exc:  # a model that exits must not look like a success
            raise ModelFileError(
                f"build() of the model file called sys.exit({exc.code!r})", model=str(self.path),
                hint="build() must return the Diagram (DiagramBuilder(...).build()), not exit",
            ) from exc
        except Exception as exc:  # noqa: BLE001 - user code; reported with its file
            raise ModelFileError(
                "build() of the model file raised an exception",
                model=str(self.path),
                found=f"{type(exc).__name__}: {exc}",
                hint="run with --debug for the traceback",
            ) from exc
        if isinstance(diagram, DiagramBuilder):
            raise ModelFileError(
                "build() returned a DiagramBuilder, not a Diagram",
                model=str(self.path),
                hint="return builder.build()",
            )
        if not isinstance(diagram, Diagram):
            raise ModelFileError(
                "build() did not return a Diagram",
                model=str(self.path),
                expected="a blockrc Diagram (DiagramBuilder(...).build())",
                found=type(diagram).__name__,
            )
        return diagram


def load_model(path: Path | str) -> ModelFile:
    """Execute the model file at ``path`` and return it.

    The file's folder is on ``sys.path`` while it loads and builds, so a model
    can import helper modules next to it.

    Raises
    ------
    ModelFileError
        The file does not exist, is not a ``.py`` file, fails to execute, has no
        ``build()``, or has an invalid ``STOP_TIME`` / ``SIGNALS``.
    """
    path = Path(path)
    if not path.exists():
        raise ModelFileError(
            "model file not found", model=str(path), hint="give the path of a Python file that defines build()"
        )
    if not path.is_file() or path.suffix != ".py":
        raise ModelFileError(
            "model file must be a Python file", model=str(path), expected="a file ending in .py", found=path.name
        )
    module_name = f"_blockrc_model_{path.stem}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise ModelFileError("model file cannot be imported", model=str(path))
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        with _model_folder_on_path(path):
            spec.loader.exec_module(module)
    except BlockrcError as exc:
        sys.modules.pop(module_name, None)
        exc.context.setdefault("model", str(path))
        raise
    except SystemExit as exc:  # e.g. a script's `sys.exit(main())` run on import
        sys.modules.pop(module_name, None)
        raise ModelFileError(
            f"the model file called sys.exit({exc.code!r}) while loading", model=str(path),
            hint="a model file defines build(); guard script code with `if __name__ == \"__main__\":`",
        ) from exc
    except Exception as exc:  # noqa: BLE001 - user code; reported with its file
        sys.modules.pop(module_name, None)
        raise ModelFileError(
            "model file raised an exception while loading",
            model=str(path),
            found=f"{type(exc).__name__}: {exc}",
            hint="run with --debug for the traceback",
        ) from exc
    build = getattr(module, "build", None)
    if build is None:
        raise ModelFileError(
            "model file defines no build() function",
            model=str(path),
            hint="define build(**options) returning the Diagram",
        )
    if not callable(build):
        raise ModelFileError(
            "build in the model file is not a function", model=str(path), found=type(build).__name__
        )
    return ModelFile(path, module, build, _stop_time(module, path), _signals(module, path))


def parse_model_options(tokens: Sequence[str], model: ModelFile) -> dict[str, Any]:
    """Turn ``["--name", "value", "--flag", ...]`` into keyword arguments of ``build``.

    Parameters
    ----------
    tokens : sequence of str
        The command-line arguments the command itself did not recognise.
    model : ModelFile
        The loaded model, whose ``build`` signature gives the names and types.

    Raises
    ------
    ModelOptionError
        A stray value, an option ``build`` does not accept, or a value that does
        not convert to the parameter's type.
    """
    raw = _split_options(tokens)
    if not raw:
        return {}
    parameters, takes_any = _build_parameters(model)
    options: dict[str, Any] = {}
    for name, value in raw.items():
        if name not in parameters:
            if takes_any:
                options[name] = value
                continue
            accepted = [f"--{p.replace('_', '-')}" for p in parameters]
            raise ModelOptionError(
                "unknown option (neither an option of the command nor of the model's build())",
                option=f"--{name.replace('_', '-')}",
                model=str(model.path),
                expected=f"one of the model options {accepted}" if accepted else "no model options (build() takes none)",
            )
        options[name] = _convert(value, parameters[name], name, model)
    return options


# ---------------------------------------------------------------- helpers
@contextlib.contextmanager
def _model_folder_on_path(path: Path) -> Iterator[None]:
    folder = str(path.resolve().parent)
    added = folder not in sys.path
    if added:
        sys.path.insert(0, folder)
    try:
        yield
    finally:
        if added and folder in sys.path:
            sys.path.remove(folder)


def _stop_time(module: ModuleType, path: Path) -> Optional[float]:
    if not hasattr(module, "STOP_TIME"):
        return None
    value = module.STOP_TIME
    try:
        stop = float(value)
    except (TypeError, ValueError):
        stop = float("nan")
    if isinstance(value, bool) or not stop > 0 or stop == float("inf"):
        raise ModelFileError(
            "STOP_TIME of the model file must be a positive number of seconds", model=str(path), found=repr(value)
        )
    return stop


def _signals(module: ModuleType, path: Path) -> tuple[str, ...]:
    value = getattr(module, "SIGNALS", ())
    if isinstance(value, str):
        value = [s for s in value.split(",") if s.strip()]
    try:
        names = tuple(value)
    except TypeError:
        names = (value,)
    if not all(isinstance(n, str) for n in names):
        raise ModelFileError(
            "SIGNALS of the model file must be signal names", model=str(path),
            expected="a list of str such as ['plant/x.y', 'u']", found=repr(value),
        )
    return tuple(n.strip() for n in names)


def _split_options(tokens: Sequence[str]) -> dict[str, Any]:
    options: dict[str, Any] = {}
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if not token.startswith("--") or len(token) == 2:
            raise ModelOptionError(
                "unexpected argument", found=repr(token),
                hint="model options read --name value and come after the model file",
            )
        key, eq, text = token[2:].partition("=")
        value: Any = text
        if not eq:
            if i + 1 < len(tokens) and not tokens[i + 1].startswith("--"):
                value = tokens[i + 1]
                i += 1
            else:
                value = True
        name = key.replace("-", "_")
        if not name.isidentifier():
            raise ModelOptionError("invalid option name", found=repr(token))
        if name in options:
            raise ModelOptionError("option given twice", option=f"--{key}")
        options[name] = value
        i += 1
    return options


def _build_parameters(model: ModelFile) -> tuple[dict[str, inspect.Parameter], bool]:
    try:
        signature = inspect.signature(model.build_function)
    except (TypeError, ValueError) as exc:
        raise ModelFileError("cannot read the signature of build()", model=str(model.path)) from exc
    try:
        hints = typing.get_type_hints(model.build_function)
    except Exception:  # noqa: BLE001 - unresolvable annotations: fall back to defaults
        hints = {}
    parameters: dict[str, inspect.Parameter] = {}
    takes_any = False
    for p in signature.parameters.values():
        if p.kind is inspect.Parameter.VAR_KEYWORD:
            takes_any = True
        elif p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY):
            parameters[p.name] = p.replace(annotation=hints.get(p.name, p.annotation))
    return parameters, takes_any


def _target_type(parameter: inspect.Parameter) -> Optional[type]:
    annotation = parameter.annotation
    if annotation in _CONVERTIBLE:
        return annotation
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if len(args) == 1 and args[0] in _CONVERTIBLE:
        return args[0]
    default = parameter.default
    if default is not inspect.Parameter.empty and default is not None:
        for kind in _CONVERTIBLE:
            if type(default) is kind or (kind is Path and isinstance(default, Path)):
                return kind
    return None


def _convert(value: Any, parameter: inspect.Parameter, name: str, model: ModelFile) -> Any:
    kind = _target_type(parameter)
    option = f"--{name.replace('_', '-')}"
    if value is True:
        if kind in (None, bool):
            return True
        raise ModelOptionError("model option needs a value", option=option, model=str(model.path),
                               expected=kind.__name__ if kind else None)
    if kind is None or kind is str:
        return value
    if kind is bool:
        if value.lower() in _TRUE:
            return True
        if value.lower() in _FALSE:
            return False
        raise ModelOptionError("model option expects true or false", option=option, model=str(model.path),
                               found=repr(value))
    try:
        return kind(value)
    except ValueError as exc:
        raise ModelOptionError(
            "model option has the wrong type", option=option, model=str(model.path),
            expected=kind.__name__, found=repr(value),
        ) from exc
