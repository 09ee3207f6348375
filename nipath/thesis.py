"""The thesis table: planned-robot counts over the suite of docs/design.md §6, and power-law fits.

The thesis (chapter 3) fits ``y = a x^b`` (``x`` obstacles, ``y`` robots planned) per
shape and pattern for formations 1-2, and ``y = A + B x`` for formations 3-4; the
captions of its Figs. 3.3-3.26 give all 24 (``PUBLISHED``).  :func:`compare` sets ours
next to them point by point and :func:`judgement` says whether enough agree (issue 31);
``THESIS_REFERENCE`` sums up the trends per pattern and formation in words.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from nipath.api import plan_json
from nipath.scenarios import Scenario, suite

__all__ = [
    "PUBLISHED",
    "THESIS_REFERENCE",
    "Comparison",
    "Fit",
    "PublishedFit",
    "Row",
    "agrees",
    "compare",
    "fit_line",
    "fit_power_law",
    "fits",
    "log_gap",
    "run_suite",
]


@dataclass(frozen=True, slots=True)
class PublishedFit:
    """One of the thesis's 24 fitted curves (the caption of its figure).

    Formations 1-2 are ``y = a x^b``; formations 3-4 are ``y = A + B x`` (``a`` holds
    ``A`` and ``b`` holds ``B``).  ``x`` is the number of obstacles, ``y`` the robots
    planned.
    """

    shape: str
    pattern: int
    formation: int
    figure: str
    a: float
    b: float

    @property
    def power(self) -> bool:
        """``True`` for ``y = a x^b`` (formations 1-2), ``False`` for ``y = A + B x``."""
        return self.formation in (1, 2)

    def at(self, x: float) -> float:
        """Return the curve's robots planned at ``x`` obstacles.

        Parameters
        ----------
        x : float

        Returns
        -------
        float

        Examples
        --------
        >>> round(PUBLISHED[0].at(4), 2)   # Fig. 3.3: 80.98 * 4 ** -0.39941
        46.55
        """
        return self.a * x**self.b if self.power else self.a + self.b * x


def _published() -> tuple[PublishedFit, ...]:
    # The captions of Figs. 3.3-3.26, in the thesis's order: triangles, squares,
    # hexagons for pattern 1 (Figs. 3.3-3.14), then the same for pattern 2 (3.15-3.26).
    values = {
        ("triangle", 1): ((80.98, -0.39941), (75.10, -0.32356), (2.61467, 0.00733),
                          (2.75676, 0.0001904)),
        ("square", 1): ((62.36247, -0.25651), (58.62443, -0.25207), (2.338, -0.006),
                        (2.0, 0.0)),
        ("hexagon", 1): ((68.85241, -0.30887), (79.73639, -0.40808), (2.01333, 0.00667),
                         (2.01333, 0.00667)),
        ("triangle", 2): ((49.57315, -0.1271), (47.11889, -0.11308), (10.51476, -0.04619),
                          (10.84562, -0.0379)),
        ("square", 2): ((39.18428, -0.08852), (41.18162, -0.07852), (8.3519, -0.02048),
                        (8.3519, -0.02048)),
        ("hexagon", 2): ((55.88006, -0.22802), (51.43823, -0.17723), (8.31095, -0.00524),
                         (8.05448, -0.01562)),
    }  # fmt: skip
    out = []
    figure = 3
    for (shape, pattern), curves in values.items():
        for formation, (a, b) in enumerate(curves, start=1):
            out.append(PublishedFit(shape, pattern, formation, f"3.{figure}", a, b))
            figure += 1
    return tuple(out)


#: The thesis's 24 published fits, Figs. 3.3-3.26 of its chapter 3.
PUBLISHED: tuple[PublishedFit, ...] = _published()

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


def fit_line(x: Iterable[float], y: Iterable[float]) -> tuple[float, float, int]:
    """Fit ``y = A + B x`` by least squares, as the thesis does for formations 3-4.

    Parameters
    ----------
    x, y : iterable of float

    Returns
    -------
    A, B : float
        ``nan`` when fewer than two points are given.
    points : int

    Examples
    --------
    >>> A, B, n = fit_line([4, 9, 16], [2.0, 2.5, 3.2])
    >>> round(A, 3), round(B, 4), n
    (1.6, 0.1, 3)
    """
    pts = [(float(u), float(v)) for u, v in zip(x, y, strict=True)]
    if len(pts) < 2:
        return math.nan, math.nan, len(pts)
    slope, intercept = np.polyfit([p[0] for p in pts], [p[1] for p in pts], 1)
    return float(intercept), float(slope), len(pts)


def _published_for(shape: str, pattern: int, formation: int) -> PublishedFit:
    for p in PUBLISHED:
        if (p.shape, p.pattern, p.formation) == (shape, pattern, formation):
            return p
    raise KeyError((shape, pattern, formation))


def log_gap(rows: Iterable[Row], *, smoothing: str = "thesis") -> float:
    """Return the calibration metric: the mean ``|log max(n, 1) - log max(y, 1)|``.

    ``n`` is a case's planned count, ``y`` the thesis's curve for its shape, pattern
    and formation at its obstacle count; the mean runs over the rows planned with
    ``smoothing``.  0 is a perfect match; 0.1 is about 10 % off on average.

    Parameters
    ----------
    rows : iterable of Row
    smoothing : str, default "thesis"

    Returns
    -------
    float
        ``nan`` when no row has that smoothing.
    """
    gaps = [
        abs(
            math.log(max(r.planned, 1))
            - math.log(max(_published_for(r.shape, r.pattern, r.formation).at(r.obstacles), 1.0))
        )
        for r in rows
        if r.smoothing == smoothing
    ]
    return float(np.mean(gaps)) if gaps else math.nan


def agrees(ours: float, theirs: float) -> bool:
    """Say whether a planned count agrees with the thesis's curve at one obstacle count.

    Within ``max(0.4 * theirs, 2)`` robots of it (issue 31's rule).

    Parameters
    ----------
    ours, theirs : float

    Returns
    -------
    bool

    Examples
    --------
    >>> agrees(30, 46.5), agrees(25, 46.5), agrees(4, 2.3), agrees(5, 2.3)
    (True, False, True, False)
    """
    return abs(ours - theirs) <= max(0.4 * theirs, 2.0)


@dataclass(frozen=True, slots=True)
class Comparison:
    """Our planned counts of one shape, pattern and formation against the thesis's fit.

    ``a, b`` are our fit of the thesis's form (``y = a x^b`` for formations 1-2, and
    ``y = A + B x`` for 3-4, ``A`` in ``a``); ``gap`` is the largest
    ``|ours - theirs| / theirs`` at any obstacle count, ``worst_at`` that count.
    """

    published: PublishedFit
    smoothing: str
    a: float
    b: float
    points: int
    gap: float
    worst_at: int
    #: Every obstacle count within the rule of :func:`agrees`.
    close: bool
    #: Formations 1-2: our ``b < 0`` (the count falls); always ``True`` for 3-4.
    falls: bool
    counts: tuple[tuple[int, int], ...]

    @property
    def agree(self) -> bool:
        """The fit agrees: close at every obstacle count, and falling where it must."""
        return self.close and self.falls


def compare(rows: Iterable[Row], *, smoothing: str = "thesis") -> list[Comparison]:
    """Compare each shape, pattern and formation planned with ``smoothing`` to the thesis.

    Parameters
    ----------
    rows : iterable of Row
    smoothing : str, default "thesis"

    Returns
    -------
    list of Comparison
        In the thesis's figure order; only the curves with rows.
    """
    chosen = [r for r in rows if r.smoothing == smoothing]
    out = []
    for pub in PUBLISHED:
        sel = sorted(
            (r.obstacles, r.planned)
            for r in chosen
            if (r.shape, r.pattern, r.formation) == (pub.shape, pub.pattern, pub.formation)
        )
        if not sel:
            continue
        xs = [x for x, _ in sel]
        ys = [y for _, y in sel]
        if pub.power:
            a, b, n = fit_power_law(xs, ys)
            # A count that cannot be fitted (fewer than two planned) does not fall, nor
            # does a constant one whose fitted b is a rounding error below 0.
            falls = n >= 2 and b < -1e-9
        else:
            a, b, n = fit_line(xs, ys)
            falls = True
        gaps = [(abs(y - pub.at(x)) / pub.at(x), x) for x, y in sel]
        gap, worst = max(gaps)
        close = all(agrees(y, pub.at(x)) for x, y in sel)
        out.append(Comparison(pub, smoothing, a, b, n, gap, worst, close, falls, tuple(sel)))
    return out


#: Of the 24 published fits, how many must agree (issue 31).
NEEDED = 20


def needed(judged: int) -> int:
    """Return how many of ``judged`` fits must agree: 20 of 24, in proportion for fewer.

    Parameters
    ----------
    judged : int

    Returns
    -------
    int

    Examples
    --------
    >>> needed(24), needed(8), needed(0)
    (20, 7, 0)
    """
    return math.ceil(NEEDED * judged / len(PUBLISHED))


def _formula(power: bool, a: float, b: float) -> str:
    if math.isnan(a) or math.isnan(b):
        return "-"
    if power:
        return f"{a:.2f} x^{b:.3f}"
    # A slope that rounds to zero prints as "+ 0.0000 x", never "- 0.0000 x".
    sign = "-" if round(b, 4) < 0 else "+"
    return f"{a:.2f} {sign} {abs(b):.4f} x"


def comparison_table(comps: Iterable[Comparison]) -> str:
    """Format the comparisons as a Markdown table, one row per published fit.

    Parameters
    ----------
    comps : iterable of Comparison

    Returns
    -------
    str
    """
    lines = [
        "| fig. | shape | pattern | formation | thesis | ours | largest gap | agrees |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in comps:
        p = c.published
        why = "yes"
        if not c.agree:
            reasons = []
            if not c.close:
                x, n = max(
                    c.counts, key=lambda xn: abs(xn[1] - p.at(xn[0])) - max(0.4 * p.at(xn[0]), 2.0)
                )
                reasons.append(f"{n} planned at {x} obstacles, thesis {p.at(x):.1f}")
            if not c.falls:
                reasons.append("does not fall")
            why = "no: " + "; ".join(reasons)
        lines.append(
            f"| {p.figure} | {p.shape} | {p.pattern} | {p.formation} "
            f"| {_formula(p.power, p.a, p.b)} | {_formula(p.power, c.a, c.b)} "
            f"| {100 * c.gap:.0f} % at {c.worst_at} | {why} |"
        )
    return "\n".join(lines)


#: The grids of ``nipath bench thesis --quick``.
QUICK_KS = (2, 5, 9)


def describe_reading(reading: dict[str, Any]) -> str:
    """Say in words what a reading's keyword arguments (:class:`nipath.scenarios.Reading`) set.

    Parameters
    ----------
    reading : dict
        ``robots``, ``obstacle_radius``, ``zigzag``, ``phase``.

    Returns
    -------
    str

    Examples
    --------
    >>> describe_reading({"robots": 40, "obstacle_radius": None, "zigzag": 30.0,
    ...                   "phase": "in"})
    '40 robots, obstacles of circumradius 0.35 of the cell, zigzag 30 in phase'
    """
    radius = reading["obstacle_radius"]
    size = "0.35 of the cell" if radius is None else f"{radius:g}"
    phase = "in phase" if reading["phase"] == "in" else "in counter-phase"
    return (
        f"{reading['robots']} robots, obstacles of circumradius {size}, "
        f"zigzag {reading['zigzag']:g} {phase}"
    )


def judgement(rows: list[Row], comps: list[Comparison]) -> tuple[str, bool]:
    """Return the published fits next to ours with the verdict, and whether it passes.

    Parameters
    ----------
    rows : list of Row
    comps : list of Comparison
        From :func:`compare` (empty when the thesis smoothing was not run).

    Returns
    -------
    text : str
        The rule, the table of :func:`comparison_table` and the count that agrees.
    passed : bool
        At least :func:`needed` of the fits agree (``True`` when nothing was judged).
    """
    if not comps:
        return "not judged against the thesis's fits: run the thesis smoothing for that", True
    agree = sum(c.agree for c in comps)
    need = needed(len(comps))
    power = [c for c in comps if c.published.power]
    text = (
        "The thesis's published fits (Figs. 3.3-3.26) next to ours, thesis strategy and "
        "thesis smoothing.\nA fit agrees when at every obstacle count |ours - thesis| <= "
        "max(0.4 thesis, 2) robots, and, for formations 1-2, our b < 0.\n"
        f"{comparison_table(comps)}\n\n"
        f"{agree} of {len(comps)} fits agree ({need} needed); "
        f"{sum(c.falls for c in power)} of {len(power)} formation 1-2 fits fall; "
        f"mean |log planned - log thesis| = {log_gap(rows):.3f}"
    )
    return text, agree >= need
