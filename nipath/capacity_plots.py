"""Figures for ``nipath bench capacity --plot DIR`` and ``nipath bench thesis --plot DIR``.

Matplotlib, the ``[bench]`` extra.  Capacity: one figure per obstacle shape and pattern,
one panel per formation, robots planned in wave 1 against the number of obstacles, both
strategies on one panel, as the thesis draws its Figs. 3.3-3.26; also one picture of a
lanes plan on an aisles floor.  Thesis: the same panels with our planned counts and the
thesis's published curve (:func:`draw_thesis`).
"""

from __future__ import annotations

from pathlib import Path

from nipath.api import plan_json
from nipath.capacity import CapacityRow
from nipath.render import render_svg
from nipath.scenarios import aisles
from nipath.thesis import PUBLISHED, Row

__all__ = ["draw", "draw_thesis"]


def draw_thesis(rows: list[Row], outdir: Path) -> list[Path]:
    """Draw our planned counts against the thesis's curves, one figure per shape and pattern.

    Parameters
    ----------
    rows : list of Row
        From :func:`nipath.thesis.run_suite`; each smoothing mode gets its own markers.
    outdir : Path

    Returns
    -------
    list of Path
        The files written, ``thesis-<shape>-p<pattern>.png``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    robots = max((r.robots for r in rows), default=0)
    xs = np.linspace(4, 81, 200)
    for shape in sorted({r.shape for r in rows}):
        for pattern in sorted({r.pattern for r in rows if r.shape == shape}):
            fig, axes = plt.subplots(1, 4, figsize=(16, 4))
            for pub in (p for p in PUBLISHED if (p.shape, p.pattern) == (shape, pattern)):
                ax = axes[pub.formation - 1]
                ys = np.array([pub.at(x) for x in xs])
                ax.plot(xs, ys, "k-", label=f"thesis, Fig. {pub.figure}")
                # The band of nipath.thesis.agrees: within max(0.4 y, 2) of the curve.
                band = np.maximum(0.4 * ys, 2.0)
                ax.fill_between(xs, ys - band, ys + band, color="k", alpha=0.08, label="agrees")
                for mode, style in (("thesis", "o"), ("curvature", "x")):
                    pts = sorted(
                        (r.obstacles, r.planned)
                        for r in rows
                        if (r.shape, r.pattern, r.formation, r.smoothing)
                        == (shape, pattern, pub.formation, mode)
                    )
                    if pts:
                        ax.plot(*zip(*pts, strict=True), style, label=f"ours, {mode} smoothing")
                ax.set_title(f"formation {pub.formation}")
                ax.set_xlabel("obstacles")
                ax.set_ylim(bottom=0)
                ax.grid(alpha=0.3)
                ax.legend(fontsize="small")
            axes[0].set_ylabel(f"robots planned (of {robots})")
            fig.suptitle(f"{shape}s, pattern {pattern}: ours against the thesis")
            fig.tight_layout()
            path = outdir / f"thesis-{shape}-p{pattern}.png"
            fig.savefig(path, dpi=100)
            plt.close(fig)
            written.append(path)
    return written


def draw(rows: list[CapacityRow], outdir: Path) -> list[Path]:
    """Draw the capacity figures into ``outdir``.

    Parameters
    ----------
    rows : list of CapacityRow
    outdir : Path

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    thesis = [r for r in rows if r.suite == "thesis"]
    for shape in sorted({r.shape for r in thesis}):
        for pattern in sorted({r.pattern for r in thesis}):
            fig, axes = plt.subplots(1, 4, figsize=(16, 4), sharey=True)
            for f, ax in zip((1, 2, 3, 4), axes, strict=True):
                for strategy, style in (("thesis", "o--"), ("lanes", "s-")):
                    pts = sorted(
                        (r.obstacles, r.wave1)
                        for r in thesis
                        if r.shape == shape
                        and r.pattern == pattern
                        and r.formation == f
                        and r.strategy == strategy
                    )
                    if pts:
                        ax.plot(*zip(*pts, strict=True), style, label=strategy)
                ax.set_title(f"formation {f}")
                ax.set_xlabel("obstacles")
                ax.grid(alpha=0.3)
            axes[0].set_ylabel("robots planned in wave 1 (of 40)")
            axes[0].legend()
            fig.suptitle(f"{shape}s, pattern {pattern}")
            fig.tight_layout()
            path = outdir / f"capacity-{shape}-p{pattern}.png"
            fig.savefig(path, dpi=100)
            plt.close(fig)
            written.append(path)
    for suite in ("aisles", "random"):
        sub = [r for r in rows if r.suite == suite]
        if not sub:
            continue
        fig, ax = plt.subplots(figsize=(6, 4))
        for strategy, style in (("thesis", "o--"), ("lanes", "s-")):
            shares = sorted(
                (r.obstacles, r.wave1 / r.robots) for r in sub if r.strategy == strategy
            )
            if shares:
                ax.plot(*zip(*shares, strict=True), style, label=strategy)
        ax.set_xlabel("obstacles")
        ax.set_ylabel("share of robots planned in wave 1")
        ax.set_title(f"{suite} floors")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        path = outdir / f"capacity-{suite}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    floor = aisles(40, 50, seed=0).request
    svg = render_svg(floor, plan_json(floor))
    path = outdir / "lanes-aisles.svg"
    path.write_text(svg, encoding="utf-8")
    written.append(path)
    try:
        import cairosvg

        png = outdir / "lanes-aisles.png"
        cairosvg.svg2png(bytestring=svg.encode(), write_to=str(png))
        written.append(png)
    except ImportError:  # the picture stays an SVG without cairosvg
        pass
    return written
