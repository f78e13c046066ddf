"""The public face of the measurement half: compare, diagnose and fit, each with a result that prints its report.

Modelled on lmfit (``Model(...).fit(...)`` returning a result with ``fit_report()``)::

    from bearingtrade.fitting import Analysis
    analysis = Analysis(joint, data, sigma="2%")      # data: a Measurements (bearingtrade.read_measurements)
    print(analysis.diagnose().report())
    result = analysis.fit(["thermal_preload", "seal_drag"])
    result.params, result.stderr, result.rmse_after_Nm, result.joint

The package root (:func:`bearingtrade.compare`, :func:`bearingtrade.diagnose`, :func:`bearingtrade.fit`)
wraps these and also reads a CSV path. Every call goes through the same library functions as the
CLI (:func:`~bearingtrade.fitting.compare.compare`, :func:`~bearingtrade.fitting.diagnose.diagnose`,
:func:`~bearingtrade.fitting.workflow.fit_workflow`), so a result's :meth:`~Result.as_dict` holds the
numbers that ``--json`` prints. This module is light: the fitting machinery (scipy) is imported by
the calls that need it.
"""

from __future__ import annotations

import math
import numbers
import textwrap
from dataclasses import dataclass, field
from os import PathLike
from typing import Any, Sequence

from ..errors import InputError
from ..formats import fmt_p

#: Width of the plain-text reports [characters].
REPORT_WIDTH = 78


def declared_sigma(sigma: Any):
    """A declared measurement uncertainty from what ``--sigma`` accepts, or a number [N*m].

    Parameters
    ----------
    sigma : None, str or real number
        None: the joint's ``[measurement]`` (or none). A string as for ``--sigma``: ``"2%"`` (of
        reading), ``"1e-5Nm"``, ``"0.01ozin"``, ``"0.5deg"`` (breakaway angle), or a comma-separated
        mix. A number: an absolute uncertainty (1 sd) [N*m].

    Returns
    -------
    DeclaredNoise or None
    """
    from .noise import declared_from_text
    if sigma is None:
        return None
    if isinstance(sigma, str):
        return declared_from_text(sigma)
    if isinstance(sigma, numbers.Real) and not isinstance(sigma, bool):
        v = float(sigma)
        if not math.isfinite(v) or v <= 0:
            raise InputError(f"sigma = {sigma!r}: give a positive uncertainty in N*m, or a text such as '2%'")
        return declared_from_text(f"{v!r}Nm")
    raise InputError(f"sigma = {sigma!r}: give a number in N*m or a text such as '2%', '1e-5Nm' or '2%,1e-5Nm'")


def _wrap(text: str, indent: str = "") -> str:
    return textwrap.fill(text, REPORT_WIDTH, initial_indent=indent, subsequent_indent=indent or "  ",
                         break_long_words=False, break_on_hyphens=False)


def _g(x: float | None, digits: int = 4) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}g}"


def _p_is(p: float | None) -> str:
    """``p = 0.57`` or ``p < 1e-300`` (never ``p = < ...``)."""
    text = fmt_p(p)
    return f"p {text}" if text.startswith("<") else f"p = {text}"


def _param_lines(params: dict, stderr: dict, units: dict | None = None, at_bound=()) -> list[str]:
    """``effect.param = value +/- SE unit`` lines of a nested ``{effect: {param: value}}``."""
    out = []
    for e, vals in params.items():
        for p, v in vals.items():
            se = (stderr.get(e) or {}).get(p)
            name = p if e == p else f"{e}.{p}"
            unit = (units or {}).get(f"{e}.{p}", "")
            err = f"+/- {se:.2g}" if se is not None else "+/- undetermined"
            out.append(f"  {name} = {v:.5g} {err}" + (f" {unit}" if unit and unit != "-" else "")
                       + (" (at bound)" if f"{e}.{p}" in at_bound else ""))
    return out


def _item(*keys: str, doc: str) -> property:
    """A read-only attribute that is one entry of the report dict (``self.data[k1][k2]...``)."""
    def get(self):
        out = self.data
        for k in keys:
            out = out[k]
        return out
    return property(get, doc=doc)


@dataclass
class Result:
    """What a call returned: the report dict (the ``--json`` of the CLI) and a plain-text report.

    Attributes
    ----------
    kind : str
        ``"compare"``, ``"diagnose"`` or ``"fit"``.
    data : dict
        The report, as the CLI's ``--json`` prints it (numpy arrays not yet converted).
    """

    kind: str
    data: dict[str, Any] = field(repr=False)

    def as_dict(self) -> dict[str, Any]:
        """The whole report (the same keys and numbers as the CLI's ``--json``)."""
        return self.data

    noise = _item("noise", "text", doc="The noise floor the tests judge against, in words (source and level).")

    @property
    def notes(self) -> list[str]:
        """Warnings about the data and the model (the CLI prints them as warnings)."""
        return list(self.data.get("notes", []))

    def _head(self) -> list[str]:
        r = self.data
        rows = f"n = {r['n']}" + (f" (of {r['rows_in_file']} rows)" if r["rows_in_file"] != r["n"] else "")
        return [_wrap(f"{self.kind}: {r['joint']} vs {r['data']}: {rows}, error model {r['error_model']}; "
                      f"error = predicted - measured"),
                _wrap(f"noise floor: {self.noise}")] + [_wrap(f"note: {n}") for n in self.notes]

    def report(self) -> str:
        """The report as plain text (no colour, wrapped at :data:`REPORT_WIDTH` columns).

        Here the lines every kind opens with; each result kind adds its own figures.
        """
        return "\n".join(self._head())

    def __str__(self) -> str:
        return self.report()


@dataclass
class Comparison(Result):
    """The model against the data as they stand: errors, goodness of fit against the noise, agreement."""

    rmse_Nm = _item("metrics", "rmse_Nm", doc="Root-mean-square error of the model [N*m].")

    agreement = _item("agreement", "message",
                       doc="The agreement in words (within the noise, disagrees, a unit mismatch...).")

    def report(self) -> str:
        r = self.data
        m = r["metrics"]
        lines = self._head()
        lines.append(f"RMSE {_g(m['rmse_Nm'])} N*m" + (f" ({m['rms_pct']:.2f} % rms)" if m["rms_pct"] is not None
                                                        else "") + f", bias {m['bias_Nm']:+.4g} N*m")
        lines.append(_wrap(f"goodness of fit: {r['fitness']['text']}"))
        if r["effects"]:
            lines.append(_wrap(f"effects in the model: {', '.join(r['effects'])}"))
        lines.append(_wrap(f"agreement: {self.agreement}"))
        return "\n".join(lines)


@dataclass
class Diagnosis(Result):
    """Every testable candidate effect fitted and ranked by BIC, the residual tests, and the verdict."""

    verdict = _item("verdict", "message", doc="The verdict in words.")

    confidence = _item("verdict", "confidence",
                        doc="The verdict's confidence: ``'high'``, ``'moderate'``, ``'low'`` or ``'none'``.")

    @property
    def best(self) -> str | None:
        """The best candidate effect by BIC, or None when there is none."""
        c = self.data["candidates"]
        return c[0]["effect"] if c else None

    candidates = _item("candidates", doc="The candidates, best first (each a dict: ``params``, ``stderr``, "
                                         "``rmse_Nm``, ``bic_vs_none``...).")

    def report(self) -> str:
        r = self.data
        lines = self._head()
        lines.append(_wrap(f"without a new effect: RMSE {_g(r['baseline_rmse_Nm'])} N*m, "
                           f"{r['baseline_fitness']['text']}"))
        lines.append("candidates, best first (evidence: BIC):")
        for c in r["candidates"][:5]:
            b = c["bic_vs_none"]
            lines.append(f"  {c['effect']}: BIC {abs(b):.1f} {'below' if b <= 0 else 'above'} no new effect")
            lines.append(f"    RMSE {_g(c['rmse_Nm'])} N*m, lack of fit {_p_is(c['fitness']['p_value'])}")
            lines += ["  " + s for s in _param_lines({c["effect"]: c["params"]}, {c["effect"]: c["stderr"]})]
        if len(r["candidates"]) > 5:
            lines.append(f"  ... and {len(r['candidates']) - 5} more (as_dict()['candidates'])")
        label = "verdict" if self.confidence == "none" else f"verdict ({self.confidence} confidence)"
        lines.append(_wrap(f"{label}: {self.verdict}"))
        return "\n".join(lines)


@dataclass
class FitReport(Result):
    """A fit of effects and/or inputs: values +/- standard errors, error before and after, the fitted joint."""

    #: the joint with the fitted effects and inputs (write it with ``bearingtrade.io.config.write_joint``)
    joint: Any = None

    params = _item("params", doc="Fitted values, ``{effect: {parameter: value}}`` (an input fitted by ``free``: "
                                 "``{key: {key: value}}``).")

    stderr = _item("stderr", doc="Standard errors of :attr:`params` (None: undetermined).")

    rmse_before_Nm = _item("rmse_before_Nm", doc="RMSE of the joint as given [N*m].")

    rmse_after_Nm = _item("rmse_after_Nm", doc="RMSE after the fit [N*m].")

    @property
    def summary(self) -> str:
        """One sentence on the fit against the noise (what the CLI ends with)."""
        from .workflow import summary_line
        return summary_line(self.data)

    def report(self) -> str:
        r = self.data
        lines = self._head()
        lines.append(f"fit of {', '.join(r['with'])} (values +/- standard error):")
        lines += _param_lines(r["params"], r["stderr"], r["units"], r["at_bound"])
        if r["stderr_note"]:
            lines.append(_wrap(f"note: {r['stderr_note']}"))
        for k, v in r["correlations"].items():
            lines.append(f"  correlation {k}: {v:+.3f}")
        mb, ma = r["metrics_before"], r["metrics_after"]
        lines.append(f"{'':14}{'before':>12}{'after':>12}")
        lines.append(f"{'RMSE [N*m]':14}{_g(mb['rmse_Nm']):>12}{_g(ma['rmse_Nm']):>12}")
        lines.append(f"{'BIC':14}{r['bic_before']:>12.1f}{r['bic_after']:>12.1f}")
        lines.append(f"{'lack of fit p':14}{fmt_p(r['fitness_before']['p_value']):>12}"
                     f"{fmt_p(r['fitness_after']['p_value']):>12}")
        lines.append(_wrap(self.summary))
        return "\n".join(lines)


class Analysis:
    """One joint against one set of measurements: the problem that compare, diagnose and fit share.

    Parameters
    ----------
    joint : Joint
        The joint (``bearingtrade.load_joint``).
    data : Measurements
        The measurements, read against this joint (``bearingtrade.read_measurements``).
    sigma : None, str or number, optional
        Declared measurement uncertainty (1 sd), as ``--sigma`` takes it (``"2%"``, ``"1e-5Nm"``,
        ``"2%,1e-5Nm"``, ``"0.5deg"``) or a number [N*m]; default the joint's ``[measurement]``.
    error_model : str
        As ``--error-model``: ``"auto"`` (default), ``"sigma"``, ``"relative"``, ``"absolute"``,
        ``"angle"`` or ``"stroke"``.

    Raises
    ------
    InputError, ConfigError, DataError
        A wrong argument or unusable data, named in the message.
    """

    def __init__(self, joint, data, sigma=None, error_model: str = "auto"):
        from .data import Measurements
        from .factory import problem_for
        from .problem import ERROR_MODELS
        if isinstance(data, (str, PathLike)):
            raise InputError(f"data = {str(data)!r}: read the file first, with bearingtrade.read_measurements"
                             f"(path, joint), or call bearingtrade.compare/diagnose/fit, which read a path")
        if not isinstance(data, Measurements):
            raise InputError(f"data: give the measurements as bearingtrade.read_measurements returns them, "
                             f"not a {type(data).__name__}")
        if error_model not in ERROR_MODELS:
            raise InputError(f"error_model = {error_model!r}: choose one of {', '.join(ERROR_MODELS)}")
        self.problem = problem_for(joint, data, error_model, declared_sigma(sigma))

    def compare(self) -> Comparison:
        """The model against the data as they stand (``bearingtrade compare``)."""
        from .compare import compare
        return Comparison("compare", compare(self.problem))

    def diagnose(self, robust: bool = False) -> Diagnosis:
        """Fit and rank every candidate effect the data can test, and give a verdict (``bearingtrade diagnose``).

        ``robust``: find outlier rows with a robust fit first, then rank and test on the inliers.
        """
        from .diagnose import diagnose
        return Diagnosis("diagnose", diagnose(self.problem, robust=robust))

    def fit(self, effects: Sequence[str] = (), free: Sequence[str] = (), hold_existing: bool = False,
            robust: bool = False) -> FitReport:
        """Fit effects and/or config inputs (``bearingtrade fit --with ... --free ...``).

        Parameters
        ----------
        effects : sequence of str
            Effect names to fit (``bearingtrade effects`` lists them); a single name may be a str.
        free : sequence of str
            Config inputs to fit, e.g. ``["sliding_mu"]``.
        hold_existing : bool
            Keep the joint's effects at their values (default: refit them with the new ones).
        robust : bool
            Leave out the outlier rows a robust fit finds, then fit by least squares.
        """
        from .workflow import fit_workflow
        effects = [effects] if isinstance(effects, str) else list(effects)
        free = [free] if isinstance(free, str) else list(free)
        if not effects and not free:
            raise InputError("fit: name at least one effect to fit (effects=[...]) or input (free=[...])")
        outcome = fit_workflow(self.problem, effects, free, hold_existing, robust)
        return FitReport("fit", outcome.report, joint=outcome.joint)
