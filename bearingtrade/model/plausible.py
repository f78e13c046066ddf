"""Plausible ranges of fitted physical values, each with its source: a note, never a refusal.

A fit may return any value inside a parameter's bounds, and a value that no real bearing has is
a sign that the fitted parameter absorbs something else (an unmodelled effect, a unit slip, a
wrong preload). :func:`plausibility_notes` compares fitted inputs and effect values with
:data:`RANGES` and says which value lies outside which range and why the range is what it is.
The fitted value itself is kept and reported as fitted.

The ranges are typical of the literature cited with each, wide on purpose: the note is for a
value that is clearly out of place, not for a value near an edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

#: Lubrication regimes the friction coefficient is judged by (``[friction] lubrication`` where given).
REGIMES = ("dry", "solid", "oil", "grease")
#: Regime -> the group of :data:`RANGES` entries that applies to it.
REGIME_GROUP = {"dry": "dry or solid-lubricated", "solid": "dry or solid-lubricated",
                "oil": "oil- or grease-lubricated", "grease": "oil- or grease-lubricated"}


@dataclass(frozen=True)
class Range:
    """One plausible range: the parameter (``input`` or ``effect.param``), its bounds [its unit], why."""

    parameter: str
    low: float
    high: float
    unit: str
    what: str
    source: str
    regime: str | None = None
    #: the source in a few words, for the note (``source`` is the full reference)
    cite: str = ""
    #: "value" (the fitted value itself) or "relative" (the fitted value over the configured one, minus 1)
    kind: str = "value"

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the range (bounds included).

        Parameters
        ----------
        value : float
            The fitted value [the range's unit], or for a relative range its fraction of the configured
            value minus 1 [-].
        """
        return self.low <= value <= self.high

    def text(self) -> str:
        """The range in words, e.g. ``0.005 to 0.2`` or ``-50% to +50% of the configured value``."""
        u = f" {self.unit}" if self.unit not in ("", "-") else ""
        if self.kind == "relative":
            return f"{self.low:+.0%} to {self.high:+.0%} of the configured value"
        return f"{self.low:g} to {self.high:g}{u}"


#: Every plausible range, with its source. The friction coefficient has one range per lubrication regime.
RANGES: tuple[Range, ...] = (
    Range("sliding_mu", 0.05, 1.0, "-", "the sliding friction coefficient of dry or solid-lubricated steel contacts",
          "dry steel on steel in air about 0.3-0.8, clean surfaces in vacuum up to about 1; solid lubricant films "
          "(MoS2, lead, PTFE composites) about 0.05-0.3 (B. Bhushan, Introduction to Tribology, 2nd ed., Wiley 2013, "
          "ch. 4; E. W. Roberts, 'Thin solid lubricant films in space', Tribology International 23 (1990) 95-104)",
          regime="dry or solid-lubricated", cite="Bhushan 2013; Roberts 1990"),
    Range("sliding_mu", 0.005, 0.2, "-", "the sliding (traction) coefficient of oil- or grease-lubricated steel "
          "contacts", "boundary-lubricated steel about 0.05-0.15, an elastohydrodynamic film's traction about 0.01-0.1 "
          "(Bhushan 2013, ch. 7-8; T. A. Harris and M. N. Kotzalas, Rolling Bearing Analysis, 5th ed., CRC 2007, "
          "traction in lubricated contacts)", regime="oil- or grease-lubricated", cite="Bhushan 2013; Harris and Kotzalas 2007"),
    Range("hysteresis_loss_factor", 1e-5, 0.02, "-", "the rolling hysteresis loss factor of bearing steel",
          "metals rolling at elastic stresses lose well under about 1-2 % of the strain energy per cycle; the paper "
          "takes 0.05 % for its steel (D. Tabor, 'The mechanism of rolling friction II', Proc. R. Soc. A 229 (1955) "
          "198-220; K. L. Johnson, Contact Mechanics, Cambridge 1985, sec. 9.2); polymers lose far more",
          cite="Tabor 1955; Johnson 1985, sec. 9.2"),
    Range("youngs_modulus_Pa", 50e9, 650e9, "Pa", "the Young's modulus of metal and ceramic bearing materials",
          "aluminium alloys about 70 GPa, titanium about 110 GPa, bearing steels (52100, 440C) about 200 GPa, silicon "
          "nitride about 310 GPa, tungsten carbide about 600 GPa (Harris and Kotzalas 2007, material tables; "
          "M. F. Ashby, Materials Selection in Mechanical Design, 4th ed., 2011)", cite="Harris and Kotzalas 2007; Ashby 2011"),
    Range("preload_error.fraction", -0.5, 0.5, "-", "a preload error of a set joint",
          "spacer tolerance, settling and a mis-set nut move a matched pair's preload by tens of percent; an error "
          "beyond +/-50 % means the joint is not the one modelled (a lost or doubled preload), not a tolerance "
          "(bearingtrade issue #18)", cite="docs/measurement-files.md"),
    Range("axial_preload_N", -0.5, 0.5, "N", "a fitted preload against the configured one",
          "as for preload_error: beyond +/-50 % of the set preload the joint is not the one modelled "
          "(bearingtrade issue #18)", cite="docs/measurement-files.md", kind="relative"),
)


def _value_of(params: Mapping[str, Mapping[str, float]], parameter: str) -> float | None:
    """A fitted value from ``{effect or input: {param: value}}`` (an input fits as ``{key: {key: value}}``)."""
    head, _, tail = parameter.partition(".")
    group = params.get(head)
    if not group:
        return None
    v = group.get(tail or head)
    return None if v is None or not math.isfinite(float(v)) else float(v)


def plausibility_notes(params: Mapping[str, Mapping[str, float]], nominal: Mapping[str, Any] | None = None,
                       lubrication: str | None = None) -> list[dict[str, Any]]:
    """Notes on fitted values outside their plausible range (:data:`RANGES`); empty when all are plausible.

    Parameters
    ----------
    params : mapping
        Fitted values as ``fit`` reports them [each in its parameter's unit]: ``{effect: {param: value}}``,
        and a fitted input as ``{input: {input: value}}``.
    nominal : mapping, optional
        The configured inputs (for ranges relative to them, e.g. a fitted preload).
    lubrication : {None, 'dry', 'solid', 'oil', 'grease'}
        The joint's lubrication regime. None: the friction coefficient is judged against every regime,
        and the note says which it fits and which not.

    Returns
    -------
    list of dict
        ``parameter``, ``value``, ``range`` (text), ``regime``, ``source`` and ``message`` per note.
    """
    out = []
    group = REGIME_GROUP.get(lubrication) if lubrication else None
    by_param: dict[str, list[Range]] = {}
    for r in RANGES:
        by_param.setdefault(r.parameter, []).append(r)
    for parameter, ranges in by_param.items():
        v = _value_of(params, parameter)
        if v is None:
            continue
        shown = v
        if ranges[0].kind == "relative":
            base = (nominal or {}).get(parameter)
            if base is None or not float(base):
                continue
            v = v / float(base) - 1.0
        if group is not None:
            ranges = [r for r in ranges if r.regime in (None, group)]
        outside = [r for r in ranges if not r.contains(v)]
        if not outside:
            continue
        inside = [r for r in ranges if r.contains(v)]
        unit = ranges[0].unit if ranges[0].unit not in ("-", "") else ""
        value_text = f"{shown:.4g}" + (f" {unit}" if unit else "")
        if ranges[0].kind == "relative":
            value_text += f" ({v:+.0%} of the configured {float(nominal[parameter]):.4g} {unit})".rstrip()
        for r in outside:
            if inside and group is None:
                msg = (f"{parameter} = {value_text} lies outside {r.text()}, the range of {r.what}, but inside "
                       f"{inside[0].text()} for {inside[0].regime} contacts: implausible if the joint is {r.regime} "
                       f"(give [friction] lubrication to judge by one regime); kept as fitted")
            else:
                msg = (f"{parameter} = {value_text} lies outside {r.text()}, the plausible range of {r.what}"
                       + (f" (lubrication: {lubrication})" if group and r.regime else "")
                       + ": kept as fitted, but it may absorb something the model lacks (another effect, a unit "
                         "slip, a preload that is not the one set)")
            out.append({"parameter": parameter, "value": shown, "range": r.text(), "regime": r.regime,
                        "source": r.source, "message": msg + f" [source: {r.cite}]"})
    return out
