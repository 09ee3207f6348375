"""The thesis table: planned-robot counts over the suite of docs/design.md §6, and power-law fits.

The thesis (chapter 3) fits ``y = a x^b`` (``x`` obstacles, ``y`` robots planned) per
shape, pattern and formation.  Its text gives one fit exactly and ranges for the rest;
``THESIS_REFERENCE`` records those so the table can be read side by side.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from nipath.api import plan_json
from nipath.scenarios import Scenario, suite

__all__ = ["THESIS_REFERENCE", "Fit", "Row", "fit_power_law", "fits", "run_suite"]

#: What the thesis reports, per (pattern, formation).
THESIS_REFERENCE: dict[tuple[int, int], str] = {
    (1, 1): "y = a x^b, b in [-0.41, -0.08] (triangles: a = 80.98, b = -0.399)",
    (1, 2): "y = a x^b, b in [-0.41, -0.08]",
    (2, 1): "y = a x^b, b in [-0.41, -0.08]",
    (2, 2): "y = a x^b, b in [-0.41, -0.08]",
    (1, 3): "flat, y ~ 2-3",
    (1, 4): "flat, y ~ 2-3",
    (2, 3): "flat, y ~ 8-11",
    (2, 4): "flat, y ~ 8-11",
}


@dataclass(frozen=True, slots=True)
class Row:
    """One planned case of the suite."""

    shape: str
    k: int
    pattern: int
    formation: int
    smoothing: str
    obstacles: int
    robots: int
    planned: int
    verified: bool
    total_ms: float


@dataclass(frozen=True, slots=True)
class Fit:
    """A least-squares fit of ``planned = a * obstacles ** b`` in log-log space."""

    shape: str
    pattern: int
    formation: int
    smoothing: str
    a: float
    b: float
    points: int


def run_suite(
    *,
    robots: int = 40,
    smoothings: Iterable[str] = ("curvature", "thesis"),
    cases: Iterable[Scenario] | None = None,
    progress: Callable[[], None] | None = None,
    strategy: str = "thesis",
) -> list[Row]:
    """Plan every case of the suite in each smoothing mode.

    Parameters
    ----------
    robots : int, default 40
    smoothings : iterable of str, default ("curvature", "thesis")
    cases : iterable of Scenario, optional
        Defaults to the whole suite.
    progress : callable, optional
        Called once after each plan.
    strategy : str, default "thesis"
        The thesis's Stage I, which the table measures (``nipath bench capacity``
        compares it with lanes).

    Returns
    -------
    list of Row
    """
    rows = []
    chosen = list(cases) if cases is not None else list(suite(robots=robots))
    for mode in smoothings:
        for case in chosen:
            request = dict(case.request, smoothing=mode, strategy=strategy)
            out = plan_json(request)
            s = out["summary"]
            rows.append(
                Row(
                    case.shape,
                    case.k,
                    case.pattern,
                    case.formation,
                    mode,
                    case.k * case.k,
                    s["robots"],
                    s["planned"],
                    s["verified"],
                    s["timings_ms"]["total"],
                )
            )
            if progress is not None:
                progress()
    return rows


def fit_power_law(x: Iterable[float], y: Iterable[float]) -> tuple[float, float, int]:
    """Fit ``y = a x^b`` by least squares on ``log y`` against ``log x``.

    Parameters
    ----------
    x, y : iterable of float
        Points with ``y == 0`` are left out (their logarithm is undefined).

    Returns
    -------
    a, b : float
        ``nan`` when fewer than two points remain.
    points : int
        How many points the fit used.

    Examples
    --------
    >>> a, b, n = fit_power_law([4, 9, 16], [40.0, 40.0 * (9 / 4) ** -0.5, 20.0])
    >>> round(a, 6), round(b, 6), n
    (80.0, -0.5, 3)
    """
    pts = [(float(u), float(v)) for u, v in zip(x, y, strict=True) if v > 0]
    if len(pts) < 2:
        return math.nan, math.nan, len(pts)
    lx = np.log([p[0] for p in pts])
    ly = np.log([p[1] for p in pts])
    b, log_a = np.polyfit(lx, ly, 1)
    return float(math.exp(log_a)), float(b), len(pts)


def fits(rows: list[Row]) -> list[Fit]:
    """Fit the power law per shape, pattern, formation and smoothing mode.

    Parameters
    ----------
    rows : list of Row

    Returns
    -------
    list of Fit
    """
    keys = sorted({(r.shape, r.pattern, r.formation, r.smoothing) for r in rows})
    out = []
    for shape, pattern, formation, mode in keys:
        sel = [
            r
            for r in rows
            if (r.shape, r.pattern, r.formation, r.smoothing) == (shape, pattern, formation, mode)
        ]
        a, b, n = fit_power_law([r.obstacles for r in sel], [r.planned for r in sel])
        out.append(Fit(shape, pattern, formation, mode, a, b, n))
    return out
