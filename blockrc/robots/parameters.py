"""Parameters of the two-link arm: numbers or CasADi symbols.

The dynamics builders of :mod:`blockrc.robots.two_link_arm` read the fields
``J, d, m, lc, l`` (pairs: link 1, link 2) and ``g0`` of any object that
has them: an :class:`ArmParameters` (floats, embedded as constants) or an
:class:`ArmSymbols` (CasADi scalars, so the parameters become inputs of the
built Function). Both flatten in the order :data:`PARAMETER_NAMES`.
"""

from __future__ import annotations

import dataclasses
import numbers
import warnings
from dataclasses import dataclass
from typing import Any, Optional, Union

import casadi as ca
import numpy as np

from ..errors import ParameterError

PARAMETER_NAMES = ("J1", "J2", "d1", "d2", "m1", "m2", "lc1", "lc2", "l1", "l2", "g0")

#: The arm of the paper's Table 1 (link 1, link 2): the default of the arm blocks.
#: The paper's case file (``blockrc/paper/data/paper-arm.json``) pins the same
#: numbers; a test checks that they agree.
TABLE1_PLANT: dict[str, Any] = {
    "J": (0.0115, 0.0115), "d": (0.005, 0.005), "m": (0.54, 0.54), "lc": (0.085, 0.085), "l": (0.3, 0.3),
    "g0": 9.81,
}

Pair = tuple[float, float]


def _pair(value: Any, name: str, allow_zero: bool) -> Pair:
    """Two finite floats, checked positive (or non-negative)."""
    try:
        array = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ParameterError("arm parameter must be numeric", parameter=name, found=repr(value)) from exc
    bad = array.size != 2 or not np.all(np.isfinite(array)) or np.any(array < 0 if allow_zero else array <= 0)
    if bad:
        raise ParameterError(
            "arm parameter must be two finite " + ("non-negative" if allow_zero else "positive") + " numbers",
            parameter=name,
            expected="(link 1, link 2)",
            found=array.tolist(),
        )
    return (float(array[0]), float(array[1]))


def uncertainty_draw(gamma: float, seed: int) -> np.ndarray:
    """The case file's seeded draw of relative parameter errors.

    Parameters
    ----------
    gamma : float
        Uncertainty level, ``0 <= gamma < 1`` (``0.1`` means +-10 %).
    seed : int
        Seed, ``>= 0``.

    Returns
    -------
    numpy.ndarray
        ``numpy.random.default_rng(seed).uniform(-gamma, gamma, size=(3, 2))``;
        rows ``J, m, lc``, columns link 1, link 2.
    """
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ParameterError("seed must be an integer >= 0", parameter="seed", found=repr(seed))
    try:
        level = float(gamma)
    except (TypeError, ValueError) as exc:
        raise ParameterError("gamma must be a number", parameter="gamma", found=repr(gamma)) from exc
    if not 0.0 <= level < 1.0:
        raise ParameterError("gamma must lie in [0, 1)", parameter="gamma", expected="0 <= gamma < 1", found=level)
    return np.random.default_rng(int(seed)).uniform(-level, level, size=(3, 2))


@dataclass(frozen=True)
class ArmParameters:
    """Numeric parameters of the two-link arm (paper Table 1).

    Parameters
    ----------
    J : pair of float
        Link inertias about their centres of mass [kg m^2].
    d : pair of float
        Viscous joint friction [N m s/rad] (plant only).
    m : pair of float
        Link masses [kg].
    lc : pair of float
        Distances joint to centre of mass [m].
    l : pair of float
        Link lengths [m].
    g0 : float
        Gravity [m/s^2], along -y.
    """

    J: Pair
    d: Pair
    m: Pair
    lc: Pair
    l: Pair
    g0: float

    def __post_init__(self) -> None:
        for name in ("J", "m", "lc", "l"):
            object.__setattr__(self, name, _pair(getattr(self, name), name, allow_zero=False))
        object.__setattr__(self, "d", _pair(self.d, "d", allow_zero=True))
        try:
            g0 = float(self.g0)
        except (TypeError, ValueError) as exc:
            raise ParameterError("g0 must be a number", parameter="g0", found=repr(self.g0)) from exc
        if not np.isfinite(g0):
            raise ParameterError("g0 must be finite", parameter="g0", found=g0)
        object.__setattr__(self, "g0", g0)

    @classmethod
    def table1(cls) -> "ArmParameters":
        """The arm of the paper's Table 1 (:data:`TABLE1_PLANT`), friction included.

        Returns
        -------
        ArmParameters
            The default plant of :class:`~blockrc.robots.blocks.TwoLinkArm`.
        """
        return cls(**TABLE1_PLANT)

    @classmethod
    def from_case(cls, case: Optional[dict[str, Any]] = None) -> "ArmParameters":
        """The plant of a loaded case file (its ``"plant"`` entry).

        Parameters
        ----------
        case : dict
            A loaded case, e.g. :func:`blockrc.paper.case.load_case()`. Omitting it
            is deprecated: it gives :meth:`table1` (the same numbers as the
            paper's case file) and warns.

        Returns
        -------
        ArmParameters
            The plant, friction included.
        """
        if case is None:
            warnings.warn(
                "ArmParameters.from_case() without a case is deprecated; use ArmParameters.table1() "
                "or blockrc.paper.PaperCase.from_file().plant", DeprecationWarning, stacklevel=2,
            )
            return cls.table1()
        plant = case["plant"]
        return cls(**{name: plant[name] for name in ("J", "d", "m", "lc", "l", "g0")})

    def with_uncertainty(self, gamma: float, seed: int) -> "ArmParameters":
        """The controller's model for uncertainty level ``gamma``.

        Parameters
        ----------
        gamma : float
            Uncertainty level, ``0 <= gamma < 1``.
        seed : int
            Seed of the draw (:func:`uncertainty_draw`).

        Returns
        -------
        ArmParameters
            ``J, m, lc`` scaled by ``1 + delta`` (rows of the draw), ``l`` and
            ``g0`` unchanged, friction ``d = 0`` (the model has none).
        """
        delta = uncertainty_draw(gamma, seed)

        def scaled(name: str, row: int) -> Pair:
            values = np.asarray(getattr(self, name)) * (1.0 + delta[row])
            return (float(values[0]), float(values[1]))

        return dataclasses.replace(self, d=(0.0, 0.0), J=scaled("J", 0), m=scaled("m", 1), lc=scaled("lc", 2))

    def without_friction(self) -> "ArmParameters":
        """The same arm with ``d = 0``.

        Returns
        -------
        ArmParameters
            A copy with zero joint friction.
        """
        return dataclasses.replace(self, d=(0.0, 0.0))

    def to_vector(self) -> np.ndarray:
        """Flatten in the order :data:`PARAMETER_NAMES`.

        Returns
        -------
        numpy.ndarray
            Shape ``(11,)``.
        """
        return np.array([*self.J, *self.d, *self.m, *self.lc, *self.l, self.g0])


@dataclass(frozen=True, eq=False)
class ArmSymbols:
    """Arm parameters as CasADi scalars indexing one vector.

    Parameters
    ----------
    vector : casadi.SX or casadi.MX
        The 11 parameters in the order :data:`PARAMETER_NAMES`; use it as an
        input of a ``casadi.Function``.
    J, d, m, lc, l : pair of casadi.SX or casadi.MX
        Entries of ``vector``, as in :class:`ArmParameters`.
    g0 : casadi.SX or casadi.MX
        Entry of ``vector``.
    """

    vector: Any
    J: tuple[Any, Any]
    d: tuple[Any, Any]
    m: tuple[Any, Any]
    lc: tuple[Any, Any]
    l: tuple[Any, Any]
    g0: Any

    @classmethod
    def from_vector(cls, vector: Any) -> "ArmSymbols":
        """Name the entries of an 11-entry CasADi vector.

        Parameters
        ----------
        vector : casadi.SX or casadi.MX
            Parameters in the order :data:`PARAMETER_NAMES`.

        Returns
        -------
        ArmSymbols
            Fields indexing ``vector``.
        """
        if not isinstance(vector, (ca.SX, ca.MX)) or vector.numel() != len(PARAMETER_NAMES):
            raise ParameterError(
                "arm parameter vector has the wrong type or size",
                parameter="vector",
                expected=f"casadi.SX or casadi.MX with {len(PARAMETER_NAMES)} entries {PARAMETER_NAMES}",
                found=f"{type(vector).__name__} {getattr(vector, 'shape', '')}",
            )
        e = [vector[i] for i in range(len(PARAMETER_NAMES))]
        return cls(vector, (e[0], e[1]), (e[2], e[3]), (e[4], e[5]), (e[6], e[7]), (e[8], e[9]), e[10])

    @classmethod
    def create(cls, name: str = "p", kind: Any = ca.SX) -> "ArmSymbols":
        """New symbols ``kind.sym(name, 11)``.

        Parameters
        ----------
        name : str, optional
            Symbol name. Default ``"p"``.
        kind : type, optional
            ``casadi.SX`` (default) or ``casadi.MX``.

        Returns
        -------
        ArmSymbols
            Fresh parameter symbols.
        """
        return cls.from_vector(kind.sym(name, len(PARAMETER_NAMES)))


ArmParameterLike = Union[ArmParameters, ArmSymbols]
