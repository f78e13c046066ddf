"""Which data columns the residual-structure tests look at, when a file logs many channels.

The structure tests (:func:`bearingtrade.fitting.structure.residual_structure`) test every
column and every pair of columns: a file with the two model columns and 3000 logged channels
asks for 4.5 million pairwise interaction tests and did not answer in 300 s. So the tests take:

* every column the model reads (an input given per row, e.g. ``axial_preload_N``) and every
  condition an effect can use (:data:`bearingtrade.effects.CONDITIONS`, e.g. ``temperature_C``),
  always;
* of the other columns, at most ``max_other`` (default :data:`MAX_OTHER_COLUMNS`), the ones
  whose rank correlation with the residual is largest in magnitude (Spearman's rho, one
  vectorised pass over all columns: the cheap screen).

The columns left out are named in the structure report's ``skipped`` list (test ``"screen"``)
and in a note. Screening by the residual before testing makes the p-values of the kept "other"
columns optimistic (they were chosen for being large); the Holm adjustment is over the tests
run, so a finding on a screened-in channel is a lead to check, which the note says.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..effects import CONDITIONS

#: Columns beyond those the model and the effects use that the structure tests take (the rest are screened out).
MAX_OTHER_COLUMNS = 20


def _ranks(a: np.ndarray) -> np.ndarray:
    """Ranks along axis 0 (ties broken by order: a screen, not a test)."""
    return np.argsort(np.argsort(a, axis=0, kind="stable"), axis=0, kind="stable").astype(float)


def screen_columns(columns: Mapping[str, np.ndarray], resid: np.ndarray, model_columns, max_other: int):
    """Split ``columns`` into those tested and those screened out.

    Returns ``(kept, dropped)``: ``kept`` maps name -> values (the model's and the conditions' columns,
    then the ``max_other`` others with the largest |Spearman rho| with ``resid``), ``dropped`` lists the
    other names, best-ranked first. Nothing is dropped when there are at most ``max_other`` others.
    """
    always = set(model_columns) | set(CONDITIONS)
    others = [c for c in columns if c not in always]
    if len(others) <= max_other:
        return dict(columns), []
    r = np.asarray(resid, dtype=float)
    ok = np.isfinite(r)
    n = r.size
    mat = np.column_stack([np.broadcast_to(np.asarray(columns[c], dtype=float), (n,)) for c in others])[ok]
    score = np.zeros(len(others))
    finite = np.all(np.isfinite(mat), axis=0)
    if ok.sum() >= 3 and finite.any():
        rx = _ranks(mat[:, finite])
        rr = _ranks(r[ok])
        rx -= rx.mean(axis=0)
        rr -= rr.mean()
        den = np.sqrt((rx * rx).sum(axis=0) * (rr @ rr))
        with np.errstate(invalid="ignore", divide="ignore"):
            rho = np.where(den > 0, (rr @ rx) / np.where(den > 0, den, 1.0), 0.0)
        score[finite] = np.abs(rho)
    order = np.argsort(-score, kind="stable")
    keep = {others[i] for i in order[:max_other]}
    kept = {c: v for c, v in columns.items() if c in always or c in keep}
    return kept, [others[i] for i in order[max_other:]]


def listed(names: list[str], most: int = 8) -> str:
    """``a, b, c and 12 more``: the first ``most`` names of a list a note cannot print whole."""
    return ", ".join(names[:most]) + (f" and {len(names) - most} more" if len(names) > most else "")


def screen_note(dropped: list[str], kept_other: int, max_other: int) -> str:
    """The sentence that says what the structure tests did not look at."""
    shown = listed(dropped)
    return (f"the residual-structure tests took the columns the model and effects use plus the {kept_other} other "
            f"column(s) most rank-correlated with the residual; {len(dropped)} other column(s) were not tested "
            f"({shown}); --max-columns raises the cap of {max_other} (a finding on a screened-in column is a lead: "
            f"it was chosen for its correlation)")
