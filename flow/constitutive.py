"""Capillary pressure and relative permeability laws, vectorised over cells.

Small frozen classes, each a documented choice of docs/theory.md §2; the case file picks one
by ``model`` (see :func:`retention_from` and :func:`relperm_from`). Saturation means
liquid saturation ``S_l``; capillary pressure ``P_c = P_l − P_g ≤ 0`` (TOUGH's sign).

>>> vg = VanGenuchten(P0=1e4, lam=0.5, S_lr=0.1)
>>> float(vg.saturation(vg.capillary_pressure(0.4)))
0.4
>>> round(float(VanGenuchtenMualem(lam=0.5, S_lr=0.1).liquid(1.0)), 12)
1.0
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coupler.schema import Key

__all__ = ["VanGenuchten", "Exponential", "NoCapillarity", "VanGenuchtenMualem", "Corey",
           "PowerLaw", "retention_from", "relperm_from", "retention_options",
           "relperm_options"]


def _effective(S, lo: float, hi: float) -> np.ndarray:
    return np.clip((np.asarray(S, dtype=float) - lo) / (hi - lo), 0.0, 1.0)


# ------------------------------------------------------------ capillary pressure
@dataclass(frozen=True)
class VanGenuchten:
    """Van Genuchten capillary pressure in TOUGH's form (seed Eq. 16).

    ``P_c = −P0 [(S*)^(−1/λ) − 1]^(1−λ)``, ``S* = (S_l − S_lr)/(S_ls − S_lr)``, limited to
    ``−P_max`` (TOUGH's PMAX) as ``S* → 0``; zero for ``S* ≥ 1``. ``λ`` is van
    Genuchten's ``m = 1 − 1/n``; ``P0 = 1/α`` [Pa].

    Above ``S* = S_lin`` the curve is replaced by the straight line from
    ``P_c(S_lin)`` to zero at ``S* = 1``: van Genuchten's slope is infinite at full
    saturation, which stalls Newton's method where a phase appears or disappears
    (``S_lin = 1`` keeps the original curve).
    """

    P0: float
    lam: float
    S_lr: float = 0.0
    S_ls: float = 1.0
    P_max: float = 1e9
    S_lin: float = 0.99

    def __post_init__(self):
        if not (0.0 < self.lam < 1.0):
            raise ValueError(f"van Genuchten lambda must be in (0, 1), got {self.lam}")
        if not (0.0 <= self.S_lr < self.S_ls <= 1.0):
            raise ValueError(f"need 0 <= S_lr < S_ls <= 1, got {self.S_lr}, {self.S_ls}")

    def _curve(self, se):
        se = np.maximum(se, 1e-300)
        with np.errstate(over="ignore"):
            return -self.P0 * np.maximum(se ** (-1.0 / self.lam) - 1.0, 0.0) ** (1.0 - self.lam)

    def capillary_pressure(self, S) -> np.ndarray:
        se = _effective(S, self.S_lr, self.S_ls)
        pc = self._curve(se)
        if self.S_lin < 1.0:
            p_lin = self._curve(self.S_lin)
            pc = np.where(se > self.S_lin, p_lin * (1.0 - se) / (1.0 - self.S_lin), pc)
        return np.maximum(pc, -self.P_max)

    def saturation(self, P_c) -> np.ndarray:
        """Inverse of :meth:`capillary_pressure` (without the ``P_max`` limit)."""
        P_c = np.asarray(P_c, dtype=float)
        s = np.maximum(-P_c, 0.0) / self.P0
        se = (1.0 + s ** (1.0 / (1.0 - self.lam))) ** (-self.lam)
        if self.S_lin < 1.0:
            p_lin = self._curve(self.S_lin)
            se = np.where(P_c > p_lin, 1.0 - (1.0 - self.S_lin) * np.minimum(P_c, 0.0) / p_lin,
                          se)
        return self.S_lr + (self.S_ls - self.S_lr) * se


@dataclass(frozen=True)
class Exponential:
    """Gardner's exponential retention: ``S* = exp(α P_c)`` for ``P_c ≤ 0`` [α in Pa⁻¹].

    With :class:`PowerLaw` of exponent 1 it gives Gardner's ``k_r = exp(α P_c)``, for
    which Richards' equation is linear (the analytical test of the flow issue).
    """

    alpha: float
    S_lr: float = 0.0
    S_ls: float = 1.0
    P_max: float = 1e9

    def capillary_pressure(self, S) -> np.ndarray:
        se = np.maximum(_effective(S, self.S_lr, self.S_ls), 1e-300)
        return np.maximum(np.log(se) / self.alpha, -self.P_max)

    def saturation(self, P_c) -> np.ndarray:
        se = np.exp(self.alpha * np.minimum(np.asarray(P_c, dtype=float), 0.0))
        return self.S_lr + (self.S_ls - self.S_lr) * se


@dataclass(frozen=True)
class BrooksCorey:
    """Brooks and Corey (1964): ``S* = (−P_c / P_e)^(−λ)`` below the entry pressure
    ``−P_e``, ``S* = 1`` above it (λ the pore-size distribution index)."""

    P_e: float
    lam: float
    S_lr: float = 0.0
    S_ls: float = 1.0
    P_max: float = 1e9

    def capillary_pressure(self, S) -> np.ndarray:
        se = np.maximum(_effective(S, self.S_lr, self.S_ls), 1e-300)
        return np.maximum(-self.P_e * se ** (-1.0 / self.lam), -self.P_max)

    def saturation(self, P_c) -> np.ndarray:
        suction = np.maximum(-np.asarray(P_c, dtype=float), self.P_e)
        se = (suction / self.P_e) ** (-self.lam)
        return self.S_lr + (self.S_ls - self.S_lr) * se


def _check_table(what: str, x, y, increasing_y: bool, strictly: bool = True):
    """Checked table of a law: saturations ``x`` strictly increasing, the ``what``
    (capillary pressures, liquid or gas relative permeabilities) ``y`` monotonic."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.shape != y.shape or x.size < 2:
        raise ValueError(f"the saturations and the {what} need the same length, at least 2")
    if np.any(np.diff(x) <= 0):
        raise ValueError("the saturations must increase strictly")
    dy = np.diff(y) if increasing_y else -np.diff(y)
    if np.any(dy < 0) or (strictly and np.any(dy == 0)):
        how = "increase" if increasing_y else "decrease"
        raise ValueError(f"the {what} must {how}{' strictly' if strictly else ''} with "
                         f"the saturation")
    return x, y


@dataclass(frozen=True)
class RetentionTable:
    """A measured retention curve: ``P_c`` linear in ``S`` between the points, held at
    the end values beyond them (so ``saturation(P_c)`` is the inverse, linear in
    ``P_c``, held at the end saturations)."""

    S: tuple
    P_c: tuple
    S_lr: float = 0.0

    def __post_init__(self):
        S, P = _check_table("capillary pressures", self.S, self.P_c, increasing_y=True)
        if np.any(P > 0):
            raise ValueError("the capillary pressures must be ≤ 0 (suction)")
        if S[0] < 0 or S[-1] > 1:
            raise ValueError("the saturations must lie in [0, 1]")
        object.__setattr__(self, "S_lr", float(S[0]))

    def capillary_pressure(self, S) -> np.ndarray:
        return np.interp(np.asarray(S, dtype=float), self.S, self.P_c)

    def saturation(self, P_c) -> np.ndarray:
        return np.interp(np.asarray(P_c, dtype=float), self.P_c, self.S)


@dataclass(frozen=True)
class Scaled:
    """A retention law whose capillary pressure is × ``scale`` (per cell, or one
    value): Leverett's scaling of Eq. 14, ``P_c = P_c0(S) √(k₀ φ / (k φ₀))``, with
    ``scale`` that root."""

    base: object
    scale: np.ndarray

    @property
    def S_lr(self) -> float:
        return self.base.S_lr

    def capillary_pressure(self, S) -> np.ndarray:
        return self.scale * self.base.capillary_pressure(S)

    def saturation(self, P_c) -> np.ndarray:
        return self.base.saturation(np.asarray(P_c, dtype=float) / self.scale)


@dataclass(frozen=True)
class NoCapillarity:
    """``P_c = 0`` (two-phase flow only: a Richards model needs a retention curve)."""

    def capillary_pressure(self, S) -> np.ndarray:
        return np.zeros_like(np.asarray(S, dtype=float))

    def saturation(self, P_c) -> np.ndarray:
        raise ValueError("capillary_pressure model 'none' has no saturation(P_c); "
                         "a Richards model needs a retention curve")


# ---------------------------------------------------------- relative permeability
@dataclass(frozen=True)
class VanGenuchtenMualem:
    """Liquid: van Genuchten–Mualem, TOUGH IRP = 7,
    ``k_rl = √S* (1 − (1 − S*^(1/λ))^λ)²`` with ``S* = (S_l − S_lr)/(S_ls − S_lr)``.
    Gas: Corey's ``(1 − Ŝ)²(1 − Ŝ²)``, ``Ŝ = (S_l − S_lr)/(1 − S_lr − S_gr)``, or
    ``1 − k_rl`` (``gas: complement``)."""

    lam: float
    S_lr: float = 0.0
    S_ls: float = 1.0
    S_gr: float = 0.0
    gas_law: str = "corey"

    def liquid(self, S) -> np.ndarray:
        se = _effective(S, self.S_lr, self.S_ls)
        return np.sqrt(se) * (1.0 - (1.0 - se ** (1.0 / self.lam)) ** self.lam) ** 2

    def gas(self, S) -> np.ndarray:
        if self.gas_law == "complement":
            return 1.0 - self.liquid(S)
        sh = _effective(S, self.S_lr, 1.0 - self.S_gr)
        return (1.0 - sh) ** 2 * (1.0 - sh * sh)


@dataclass(frozen=True)
class Corey:
    """Corey (1954): ``k_rl = Ŝ⁴``, ``k_rg = (1 − Ŝ)²(1 − Ŝ²)``, ``Ŝ = (S_l − S_lr)/(1 − S_lr − S_gr)``."""

    S_lr: float = 0.0
    S_gr: float = 0.0

    def liquid(self, S) -> np.ndarray:
        return _effective(S, self.S_lr, 1.0 - self.S_gr) ** 4

    def gas(self, S) -> np.ndarray:
        sh = _effective(S, self.S_lr, 1.0 - self.S_gr)
        return (1.0 - sh) ** 2 * (1.0 - sh * sh)


@dataclass(frozen=True)
class PowerLaw:
    """Power laws ``k_rl = Ŝ^n_l``, ``k_rg = (1 − Ŝ)^n_g``, ``Ŝ = (S_l − S_lr)/(1 − S_lr − S_gr)``
    (``k_rl = S³`` is common for bentonite)."""

    n_l: float = 3.0
    n_g: float = 3.0
    S_lr: float = 0.0
    S_gr: float = 0.0

    def liquid(self, S) -> np.ndarray:
        return _effective(S, self.S_lr, 1.0 - self.S_gr) ** self.n_l

    def gas(self, S) -> np.ndarray:
        return (1.0 - _effective(S, self.S_lr, 1.0 - self.S_gr)) ** self.n_g


@dataclass(frozen=True)
class BrooksCoreyPermeability:
    """Brooks and Corey (1964): ``k_rl = S*^((2 + 3λ)/λ)``,
    ``k_rg = (1 − S*)² (1 − S*^((2 + λ)/λ))``, ``S* = (S_l − S_lr)/(1 − S_lr − S_gr)``."""

    lam: float
    S_lr: float = 0.0
    S_gr: float = 0.0

    def liquid(self, S) -> np.ndarray:
        return _effective(S, self.S_lr, 1.0 - self.S_gr) ** ((2.0 + 3.0 * self.lam) / self.lam)

    def gas(self, S) -> np.ndarray:
        se = _effective(S, self.S_lr, 1.0 - self.S_gr)
        return (1.0 - se) ** 2 * (1.0 - se ** ((2.0 + self.lam) / self.lam))


@dataclass(frozen=True)
class PermeabilityTable:
    """Measured relative permeabilities: linear in ``S`` between the points, held at the
    end values beyond them; without a gas column, ``k_rg = 1 − k_rl``."""

    S: tuple
    k_rl: tuple
    k_rg: tuple | None = None

    def __post_init__(self):
        _check_table("liquid values", self.S, self.k_rl, True, strictly=False)
        if self.k_rg is not None:
            _check_table("gas values", self.S, self.k_rg, False, strictly=False)
        for name, v in (("liquid", self.k_rl), ("gas", self.k_rg or (0.0,))):
            if min(v) < 0 or max(v) > 1:
                raise ValueError(f"the {name} values must lie in [0, 1]")

    def liquid(self, S) -> np.ndarray:
        return np.interp(np.asarray(S, dtype=float), self.S, self.k_rl)

    def gas(self, S) -> np.ndarray:
        if self.k_rg is None:
            return 1.0 - self.liquid(S)
        return np.interp(np.asarray(S, dtype=float), self.S, self.k_rg)


@dataclass(frozen=True)
class Floored:
    """A relative-permeability law with ``k_rl ≥ minimum`` (a minimum liquid relative
    permeability: dry cells still conduct a little, as in many benchmarks)."""

    law: object
    minimum: float

    def liquid(self, S) -> np.ndarray:
        return np.maximum(self.law.liquid(S), self.minimum)

    def gas(self, S) -> np.ndarray:
        return self.law.gas(S)


# ----------------------------------------------------------------- from a case
def _sat_keys() -> dict:
    return {"S_lr": Key("number", "residual liquid saturation", default=0.0, minimum=0.0,
                        exclusive_maximum=1.0),
            "S_ls": Key("number", "maximal liquid saturation", default=1.0,
                        exclusive_minimum=0.0, maximum=1.0),
            "P_max": Key("number", "limit of −P_c as S* → 0 (TOUGH's PMAX)", default=1e9,
                         unit="Pa", exclusive_minimum=0.0)}


def retention_options() -> dict:
    """The ``capillary_pressure`` variants of a flow section."""
    return {
        "van_genuchten": ("TOUGH's van Genuchten (seed Eq. 16).", {
            "P0": Key("number", "capillary strength P0 = 1/α", unit="Pa", exclusive_minimum=0.0),
            "lambda": Key("number", "van Genuchten m = 1 − 1/n", exclusive_minimum=0.0,
                          exclusive_maximum=1.0),
            "S_lin": Key("number", "above this S*, P_c is linear to 0 at S* = 1 (a finite "
                                   "slope at full saturation; 1: the original curve)",
                         default=0.99, exclusive_minimum=0.0, maximum=1.0),
            **_sat_keys()}),
        "exponential": ("Gardner's exponential S* = exp(α P_c).", {
            "alpha": Key("number", "α", unit="1/Pa", exclusive_minimum=0.0),
            **_sat_keys()}),
        "brooks_corey": ("Brooks and Corey: S* = (−P_c/P_e)^(−λ) below the entry "
                         "pressure.", {
            "entry_pressure": Key("number", "air-entry pressure P_e", unit="Pa",
                                  exclusive_minimum=0.0),
            "lambda": Key("number", "pore-size distribution index λ", exclusive_minimum=0.0),
            **_sat_keys()}),
        "table": ("A measured curve: P_c linear in S between the points, held at the end "
                  "values beyond them.", {
            "saturation": Key("numbers", "liquid saturations, strictly increasing in "
                                         "[0, 1]", unit="1"),
            "capillary_pressure": Key("numbers", "capillary pressures at them, ≤ 0 and "
                                                 "strictly increasing", unit="Pa")}),
        "none": ("No capillary pressure (two-phase only).", {}),
    }


def relperm_options() -> dict:
    """The ``relative_permeability`` variants of a flow section."""
    res = {"S_lr": Key("number", "residual liquid saturation", default=0.0, minimum=0.0,
                       exclusive_maximum=1.0),
           "S_gr": Key("number", "residual gas saturation", default=0.0, minimum=0.0,
                       exclusive_maximum=1.0),
           "minimum_liquid": Key("number", "lower bound of the liquid relative "
                                           "permeability", default=0.0, minimum=0.0,
                                 exclusive_maximum=1.0)}
    return {
        "van_genuchten_mualem": ("Van Genuchten–Mualem for liquid (TOUGH IRP 7).", {
            "lambda": Key("number", "van Genuchten m", exclusive_minimum=0.0,
                          exclusive_maximum=1.0),
            "S_ls": Key("number", "maximal liquid saturation", default=1.0,
                        exclusive_minimum=0.0, maximum=1.0),
            "gas": Key("string", "gas law", default="corey", choices=("corey", "complement")),
            **res}),
        "corey": ("Corey (1954).", dict(res)),
        "power_law": ("k_rl = Ŝ^n_l, k_rg = (1 − Ŝ)^n_g.", {
            "n_l": Key("number", "liquid exponent", default=3.0, exclusive_minimum=0.0),
            "n_g": Key("number", "gas exponent", default=3.0, exclusive_minimum=0.0),
            **res}),
        "brooks_corey": ("Brooks and Corey (1964).", {
            "lambda": Key("number", "pore-size distribution index λ", exclusive_minimum=0.0),
            **res}),
        "table": ("Measured values: linear in S between the points, held at the end "
                  "values beyond them.", {
            "saturation": Key("numbers", "liquid saturations, strictly increasing", unit="1"),
            "liquid": Key("numbers", "k_rl at them, non-decreasing, in [0, 1]"),
            "gas": Key("numbers", "k_rg at them, non-increasing (default: 1 − k_rl)",
                       default=None),
            "minimum_liquid": res["minimum_liquid"]}),
    }


def retention_from(cfg) -> object:
    """A capillary-pressure law from a validated ``capillary_pressure`` section
    (ValueError for a table that is not monotonic)."""
    model = cfg["model"]
    if model == "none":
        return NoCapillarity()
    if model == "table":
        return RetentionTable(tuple(cfg["saturation"]), tuple(cfg["capillary_pressure"]))
    common = dict(S_lr=cfg["S_lr"], S_ls=cfg["S_ls"], P_max=cfg["P_max"])
    if model == "van_genuchten":
        return VanGenuchten(P0=cfg["P0"], lam=cfg["lambda"], S_lin=cfg["S_lin"], **common)
    if model == "brooks_corey":
        return BrooksCorey(P_e=cfg["entry_pressure"], lam=cfg["lambda"], **common)
    return Exponential(alpha=cfg["alpha"], **common)


def _relperm_law(cfg) -> object:
    model = cfg["model"]
    if model == "van_genuchten_mualem":
        return VanGenuchtenMualem(lam=cfg["lambda"], S_lr=cfg["S_lr"], S_ls=cfg["S_ls"],
                                  S_gr=cfg["S_gr"], gas_law=cfg["gas"])
    if model == "corey":
        return Corey(S_lr=cfg["S_lr"], S_gr=cfg["S_gr"])
    if model == "brooks_corey":
        return BrooksCoreyPermeability(lam=cfg["lambda"], S_lr=cfg["S_lr"], S_gr=cfg["S_gr"])
    if model == "table":
        gas = None if cfg["gas"] is None else tuple(cfg["gas"])
        return PermeabilityTable(tuple(cfg["saturation"]), tuple(cfg["liquid"]), gas)
    return PowerLaw(n_l=cfg["n_l"], n_g=cfg["n_g"], S_lr=cfg["S_lr"], S_gr=cfg["S_gr"])


def relperm_from(cfg) -> object:
    """A relative-permeability law from a validated ``relative_permeability`` section,
    floored at ``minimum_liquid`` where that is set."""
    law = _relperm_law(cfg)
    return Floored(law, cfg["minimum_liquid"]) if cfg["minimum_liquid"] > 0 else law
