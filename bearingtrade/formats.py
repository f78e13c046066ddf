"""Number formats shared by every layer that writes for people (one convention, one function each)."""

from __future__ import annotations


def fmt_p(p: float | None) -> str:
    """A p-value for people: 2 significant digits, scientific below 0.001 with an unpadded exponent.

    ``0.5`` -> ``'0.5'``, ``0.996`` -> ``'1'``, ``0.0012`` -> ``'0.0012'``, ``0.00012`` -> ``'1.2e-4'``,
    ``1e-5`` -> ``'1e-5'``; ``None`` -> ``'-'``; anything below 1e-300 (a p that underflowed) ->
    ``'< 1e-300'`` rather than a bare 0.
    """
    if p is None:
        return "-"
    if p < 1e-300:
        return "< 1e-300"
    if p >= 1e-3:
        return f"{p:.2g}"
    mant, exp = f"{p:.1e}".split("e")
    return f"{float(mant):g}e{int(exp)}"
