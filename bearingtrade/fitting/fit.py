"""Least-squares fits of effect parameters and model inputs, with honest uncertainties.

``fit`` minimises the weighted residual of a :class:`~bearingtrade.fitting.problem.Problem`
with scipy's bounded trust-region ``least_squares`` (imported here, never at start-up).

Standard errors come from the Jacobian at the optimum, ``cov = s^2 (J^T J)^-1`` with ``s = 1``
for a known sigma and ``s^2 = RSS/(n - k)`` otherwise. They are reported as *undetermined*,
never as a meaningless number, when the fit has no degrees of freedom, when it is exact (zero
residual: no scatter to scale them by), when a parameter sits on a bound, or when the data
cannot separate it from another (near-null combinations of the normalised Jacobian). With a
known sigma and a fit that fails lack of fit, they are inflated by ``sqrt(chi^2/dof)`` and say so.

A robust fit (``loss="soft_l1"``) limits the pull of gross rows; its evidence is never quoted:
callers find the outliers robustly, then refit by ordinary least squares on the inliers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..spec import FREE_INPUTS, INPUTS
from ..effects import Effect, EffectSetting, free_input_effect
from ..errors import FitError
from .noise import Fitness
from .problem import WARM_START_ROWS, WARM_START_SUBSAMPLE, Problem

#: A BIC difference of at least this is strong evidence (Kass & Raftery, JASA 90 (1995) 773-795): the margin
#: every ranking of diagnose and its proposals uses.
EVIDENCE_STRONG = 6.0


def on_evidence_scale(r: "FitResult", n: int, c_hat: float) -> "FitResult":
    """``r`` with its BIC on the quasi-likelihood scale ``RSS/c + k ln n`` when the overdispersion ``c_hat`` > 1
    (Burnham & Anderson 2002, sec. 6.2; see :func:`bearingtrade.fitting.diagnose`); unchanged otherwise."""
    if c_hat > 1.0:
        r.bic = r.rss / c_hat + r.k * math.log(n)
    return r


@dataclass
class FitResult:
    settings: list[EffectSetting]
    fitted: list[tuple[str, str]]
    values: np.ndarray
    stderr: np.ndarray | None
    correlation: np.ndarray | None
    rss: float
    k: int
    bic: float
    predicted: np.ndarray
    rmse_Nm: float
    success: bool
    message: str
    fitness: Fitness
    unidentifiable: list[str] = field(default_factory=list)
    at_bound: list[str] = field(default_factory=list)
    stderr_note: str | None = None
    jacobian: np.ndarray | None = None
    residual: np.ndarray | None = None
    loss: str = "linear"

    @property
    def names(self) -> list[str]:
        return [f"{e}.{p}" for e, p in self.fitted]

    def params(self) -> dict[str, dict[str, float]]:
        out: dict[str, dict[str, float]] = {}
        for (eff, p), v in zip(self.fitted, self.values):
            out.setdefault(eff, {})[p] = float(v)
        return out

    def errors(self) -> dict[str, dict[str, float | None]]:
        out: dict[str, dict[str, float | None]] = {}
        for i, (eff, p) in enumerate(self.fitted):
            se = None if self.stderr is None or not np.isfinite(self.stderr[i]) else float(self.stderr[i])
            out.setdefault(eff, {})[p] = se
        return out

    def covariance(self) -> np.ndarray | None:
        if self.stderr is None or self.correlation is None:
            return None
        return self.correlation * np.outer(self.stderr, self.stderr)


def free_input_candidates(problem: Problem, keys: Sequence[str] | None = None) -> list[Effect]:
    """Config inputs as fit candidates (``sliding_mu``, ``hysteresis_loss_factor`` by default)."""
    out = []
    for key in (("sliding_mu", "hysteresis_loss_factor") if keys is None else keys):
        if key not in FREE_INPUTS:
            raise FitError(f"cannot free {key!r}; free one of {', '.join(FREE_INPUTS)}")
        if key in problem.data.overrides:
            raise FitError(f"cannot free {key!r}: the data set it row by row (column {key!r})")
        bounds, scale = FREE_INPUTS[key]
        out.append(free_input_effect(key, bounds, scale, INPUTS[key].unit, problem.joint.inputs[key]))
    return out


def _subproblem(problem: Problem) -> Problem | None:
    """A smaller problem with the same error model, whose optimum is near this one's (kept on the problem), or None.

    A large table: a seeded subsample of its rows (:meth:`~bearingtrade.fitting.problem.Problem.warm_start_problem`).
    A long trace: a window of whole strokes
    (:meth:`~bearingtrade.fitting.rig.problem.TraceProblem.warm_start_problem`), since its bins share the
    Dahl state along the path and cannot be drawn at random.
    """
    return problem.warm_start_problem(WARM_START_ROWS, WARM_START_SUBSAMPLE)


def _start(value: float, lo: float, hi: float, scale: float) -> float:
    """A starting point inside the bounds: a default on a bound moves one typical scale inside."""
    v = min(max(value, lo), hi)
    if v <= lo:
        v = lo + scale if lo + scale < hi else 0.5 * (lo + hi)
    elif v >= hi:
        v = hi - scale if hi - scale > lo else 0.5 * (lo + hi)
    return v


def _memo_key(free_settings, fixed, loss: str, f_scale: float) -> tuple | None:
    """The arguments of a fit as a hashable key: each setting's effect (by identity and name) and its values;
    None when a value is not one number (such a fit is not kept)."""
    settings = list(free_settings) + list(fixed)
    if any(np.ndim(v) != 0 for s in settings for v in s.params.values()):
        return None
    def one(s):
        return id(s.effect), s.name, tuple(sorted((k, float(v)) for k, v in s.params.items()))
    return tuple(map(one, free_settings)), tuple(map(one, fixed)), loss, float(f_scale)


def fit(problem: Problem, free: Sequence[Effect | EffectSetting], fixed: Sequence[EffectSetting] = (),
        loss: str = "linear", f_scale: float = 1.0, warm_start: bool = True) -> FitResult:
    """Fit the free effects' parameters (bounded least squares) with the ``fixed`` ones applied as they are.

    ``free`` holds effects to fit (from their defaults) or settings to refit (from their values).
    ``loss``/``f_scale`` are passed to ``least_squares`` (``"soft_l1"`` for a robust fit, with
    ``f_scale`` in weighted-residual units, i.e. about one noise sd). ``warm_start``: on a large
    problem, start from the fit on its seeded subsample (False: from the given values, for a caller
    whose values are already those of a fit of nearly the same rows).

    A problem with a ``fit_memo`` (a warm-start subsample) keeps its fits by their arguments: the
    screens of diagnose rank candidates on it, and the full fit of a candidate that passes starts
    from the very fit the screen made.
    """
    free_settings = [f if isinstance(f, EffectSetting) else EffectSetting(f, f.defaults()) for f in free]
    memo = problem.fit_memo
    if memo is None:
        return _fit(problem, free_settings, fixed, loss, f_scale, warm_start)
    key = _memo_key(free_settings, fixed, loss, f_scale)
    if key is None:
        return _fit(problem, free_settings, fixed, loss, f_scale, warm_start)
    if key not in memo:
        memo[key] = _fit(problem, free_settings, fixed, loss, f_scale, warm_start)
    return memo[key]


def _fit(problem: Problem, free_settings: list[EffectSetting], fixed: Sequence[EffectSetting], loss: str,
         f_scale: float, warm_start: bool) -> FitResult:
    from scipy.optimize import least_squares

    slots: list[tuple[int, str]] = []
    x0, lo, hi, xs = [], [], [], []
    for i, s in enumerate(free_settings):
        for pname, prm in s.effect.fitted_params.items():
            slots.append((i, pname))
            x0.append(_start(float(s.params.get(pname, prm.default)), prm.bounds[0], prm.bounds[1], prm.scale))
            lo.append(prm.bounds[0])
            hi.append(prm.bounds[1])
            xs.append(prm.scale)
    labels = [(free_settings[i].name, p) for i, p in slots]
    order = list(fixed) + free_settings

    def settings_for(x) -> list[EffectSetting]:
        params = [dict(s.params) for s in free_settings]
        for (i, pname), v in zip(slots, x):
            params[i][pname] = float(v)
        return list(fixed) + [EffectSetting(s.effect, p) for s, p in zip(free_settings, params)]

    def resid(x):
        return problem.weighted(np.asarray(problem.predict(settings_for(x)).torque_Nm, dtype=float))

    k = len(slots)
    if k == 0:
        pred = np.asarray(problem.predict(order).torque_Nm, dtype=float)
        rss = problem.rss(pred)
        return FitResult(order, [], np.array([]), None, None, rss, 0, problem.bic(rss, 0), pred,
                         float(np.sqrt(np.mean((pred - problem.y) ** 2))), True, "nothing to fit",
                         problem.fitness(rss, 0), residual=problem.weighted(pred))
    lo_a, hi_a, xs_a = np.array(lo), np.array(hi), np.array(xs)
    sub = _subproblem(problem) if warm_start else None
    if sub is not None:  # start near the optimum: a few full evaluations instead of a dozen
        x0 = list(fit(sub, free_settings, fixed, loss, f_scale).values)
    with np.errstate(all="ignore"):
        sol = least_squares(resid, np.array(x0), bounds=(lo_a, hi_a), x_scale=xs_a, method="trf",
                            loss=loss, f_scale=f_scale, max_nfev=200 * (k + 1))
    # least_squares keeps iterates strictly inside the bounds; a value within 1e-5 scales of a bound is on it
    on_lo = np.abs(sol.x - lo_a) < 1e-5 * xs_a
    on_hi = np.abs(sol.x - hi_a) < 1e-5 * xs_a
    x = np.where(on_lo, lo_a, np.where(on_hi, hi_a, sol.x))
    names = [f"{e}.{p}" for e, p in labels]
    at_bound = [names[j] for j in np.nonzero(on_lo | on_hi)[0]]
    fun = np.asarray(sol.fun, dtype=float)
    rss = float(np.sum(fun**2))
    pred = problem.y - fun * problem.scale
    fitness = problem.fitness(rss, k)
    stderr = corr = None
    note = None
    unident: list[str] = []
    J = np.asarray(sol.jac, dtype=float)
    dof = problem.n - k
    if dof <= 0:
        unident = names if dof < 0 else []
        msg = (f"{problem.n} rows for {k} parameters: no degrees of freedom left, so no standard errors"
               if dof == 0 else f"{problem.n} rows cannot determine {k} parameters")
        note = msg
    else:
        msg = sol.message
        Js = J * xs_a  # conditioned columns
        # Identifiability on unit-norm columns, so the null vectors name every parameter involved,
        # whatever their scales: a column whose typical step (x_scale) moves the weighted residuals by
        # < 1e-10 per row, or a near-null combination (condition number > 1e8).
        norms = np.linalg.norm(Js, axis=0)
        zero = norms <= 1e-10 * math.sqrt(problem.n)
        unident = [names[j] for j in np.nonzero(zero)[0]]
        if np.any(~zero):
            Jn = Js[:, ~zero] / norms[~zero]
            _, sn, vtn = np.linalg.svd(Jn, full_matrices=False)
            idx = np.nonzero(~zero)[0]
            for v in vtn[sn < 1e-8 * sn[0]]:
                unident += [names[idx[j]] for j in np.nonzero(np.abs(v) > 0.1)[0] if names[idx[j]] not in unident]
        _, s, vt = np.linalg.svd(Js, full_matrices=False)
        good = s > max(Js.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
        inv = (vt[good].T / s[good] ** 2) @ vt[good]
        if problem.known_scale:
            s2 = 1.0
            if fitness.passes is False:
                s2 = rss / dof
                note = (f"the fit fails lack of fit ({fitness.text}): standard errors inflated by "
                        f"sqrt(chi^2/dof) = {math.sqrt(s2):.3g}")
        else:
            s2 = rss / dof
        cov = inv * np.outer(xs, xs) * s2
        var = np.diag(cov).copy()
        stderr = np.sqrt(np.where(var > 0, var, np.nan))
        if problem.exact(rss):
            stderr[:] = np.nan
            note = "the fit is exact (zero residual): with no scatter left the standard errors are undetermined"
        for j, name in enumerate(names):
            if name in unident or name in at_bound:
                stderr[j] = np.nan
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(stderr, stderr)
    final = settings_for(x)
    return FitResult(final, labels, x, stderr, corr, rss, k, problem.bic(rss, k), pred,
                     float(np.sqrt(np.mean((pred - problem.y) ** 2))), bool(sol.success), str(msg), fitness,
                     unident, at_bound, note, J, fun, loss)


# ----------------------------------------------------------------------------- cross-validation

def cv_groups(problem: Problem) -> tuple[np.ndarray, str]:
    """Groups for leave-one-group-out cross-validation, and how they were formed.

    A table's: the levels of the varying column with the most levels between 3 and 12, else 10 contiguous
    blocks, else leave-one-out (:meth:`~bearingtrade.fitting.problem.Problem.cv_groups`). A trace's bins:
    contiguous blocks of strokes (time).
    """
    return problem.cv_groups()


def cross_validated_rmse(problem: Problem, result: FitResult, groups: np.ndarray) -> float | None:
    """Leave-one-group-out RMSE [N*m] by one linearised (Gauss-Newton) refit per group.

    Leaving group g out moves the parameters by ``(J^T J - J_g^T J_g)^-1 J_g^T f_g`` (exact for
    parameters that enter linearly, first-order otherwise); parameters on a bound stay fixed. The
    held-out rows are then predicted with the moved parameters. No refit: cheap at any size.
    """
    if result.residual is None or np.unique(groups).size < 3 or problem.n <= result.k + 1:
        return None
    f = result.residual
    if result.k == 0 or result.jacobian is None:
        return float(np.sqrt(np.mean((f * problem.scale) ** 2)))
    free = np.array([n not in result.at_bound for n in result.names])
    J = result.jacobian[:, free]
    if J.shape[1] == 0:
        return float(np.sqrt(np.mean((f * problem.scale) ** 2)))
    JtJ = J.T @ J
    pred_res = np.empty_like(f)
    for g in np.unique(groups):
        sel = groups == g
        Jg, fg = J[sel], f[sel]
        A = JtJ - Jg.T @ Jg
        try:
            delta = np.linalg.lstsq(A, Jg.T @ fg, rcond=1e-12)[0]
        except np.linalg.LinAlgError:
            return None
        pred_res[sel] = fg + Jg @ delta
    return float(np.sqrt(np.mean((pred_res * problem.scale) ** 2)))
