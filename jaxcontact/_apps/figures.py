"""Figures: matplotlib plots of jaxcontact results, written to files.

They use matplotlib's object-oriented API (`matplotlib.figure.Figure`, no `pyplot` state and no
`matplotlib.use`), so that making them never changes the backend of a notebook or another program.
"""

import pathlib
import textwrap

import numpy as np

from .._util.files import write_atomic

METALS = ("SS", "LCS", "BR", "CS", "Ti", "Al")


def _figure(**kwargs):
    """A new `matplotlib.figure.Figure` (matplotlib is imported here, on first use, so that
    `import jaxcontact` does not load it)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def restitution_curves(
    curves: dict, path, *, title: str, note: str = "", fitted_range: tuple[float, float] | None = None
) -> pathlib.Path:
    """Restitution against impact velocity, metallic and non-metallic spheres in two panels.

    **Arguments:**

    - `curves`: abbreviation -> (v0 in m/s, restitution) arrays.
    - `path`: the PNG to write (an SVG is written beside it).
    - `title`: the figure title; `note`: a line of provenance printed under the axes.
    - `fitted_range`: (v_min, v_max) in m/s of the data the parameters were fitted to, shaded.

    **Returns:**

    The PNG's path.
    """
    path = pathlib.Path(path)
    metals = {k: v for k, v in curves.items() if k in METALS}
    others = {k: v for k, v in curves.items() if k not in METALS}
    fig = _figure(figsize=(11, 4.5))
    axes = fig.subplots(1, 2, sharey=False)
    for ax, group, label in [
        (axes[0], metals, "metallic spheres"),
        (axes[1], others, "non-metallic spheres"),
    ]:
        if fitted_range is not None:
            ax.axvspan(*fitted_range, color="0.92", zorder=0, label="range fitted in the paper")
        for abbr, (v, e) in group.items():
            ax.plot(v, e, label=abbr)
        ax.set_xlabel("impact velocity $v_0$ (m/s)")
        ax.set_ylabel("coefficient of restitution $e$ (-)")
        ax.set_title(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=2)
    fig.suptitle(title)
    if note:
        fig.text(0.5, 0.005, note, ha="center", va="bottom", fontsize=7, color="0.3")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    _save(fig, path, svg=True)
    return path


def _save(fig, path: pathlib.Path, svg: bool = False) -> None:
    """Save `fig` as `path` (and an SVG beside it), each written atomically."""
    for target in [path] + ([path.with_suffix(".svg")] if svg else []):
        fmt = target.suffix[1:]
        write_atomic(target, lambda f, fmt=fmt: fig.savefig(f, format=fmt, dpi=120), binary=True)


def calibration_plot(calibration, path, *, title: str, note: str = "") -> pathlib.Path:
    """The data with error bars, the fitted restitution curve, and the residuals below.

    **Arguments:**

    - `calibration`: a single [`Calibration`][].
    - `path`: the PNG to write.
    - `title`: the figure title; `note`: a line of provenance printed under the axes.

    **Returns:**

    The PNG's path.
    """
    path = pathlib.Path(path)
    mask = np.asarray(calibration.mask)
    v0 = np.asarray(calibration.v0)[mask]
    e = np.asarray(calibration.restitution)[mask]
    fitted = np.asarray(calibration.fitted_restitution)[mask]
    sigma = np.asarray(calibration.sigma)[mask]
    errors = None if np.all(np.isnan(sigma)) else sigma
    span = v0.max() - v0.min()
    grid = np.linspace(max(v0.min() - 0.1 * span, 0.05 * v0.min()), v0.max() + 0.1 * span, 120)
    curve = np.asarray(calibration.predict(grid))
    fig = _figure(figsize=(7, 6))
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw=dict(height_ratios=(3, 1.2)))
    top.errorbar(v0, e, yerr=errors, fmt="o", ms=4, capsize=2, color="k", label="data")
    label = ", ".join(f"{k} = {v:.4g} ± {s:.2g}" for k, (v, s) in calibration.parameters().items())
    top.plot(grid, curve, color="C0", label=f"{type(calibration.model).__name__}: {label}")
    top.set_ylabel("coefficient of restitution $e$ (-)")
    top.grid(alpha=0.3)
    top.legend(fontsize=8)
    top.set_title(title, fontsize=10)
    bottom.errorbar(v0, e - fitted, yerr=errors, fmt="o", ms=4, capsize=2, color="k")
    bottom.axhline(0.0, color="C0")
    bottom.set_xlabel("impact velocity $v_0$ (m/s)")
    bottom.set_ylabel("data - fit (-)")
    bottom.grid(alpha=0.3)
    status = "converged" if bool(calibration.converged) else f"NOT converged: {calibration.reason}"
    bottom.set_title(f"RMS misfit {float(calibration.rms):.3g}; {status}", fontsize=8)
    if note:
        fig.text(0.5, 0.005, textwrap.fill(note, 120), ha="center", va="bottom", fontsize=6, color="0.3")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    _save(fig, path)
    return path


def panels(path, specs: list[dict], *, title: str, note: str = "", ncols: int | None = None) -> pathlib.Path:
    """A row (or grid) of line-plot panels, written as a PNG and an SVG beside it.

    **Arguments:**

    - `path`: the PNG to write.
    - `specs`: one dict per panel with keys `title`, `xlabel`, `ylabel` (with units), `lines` (a list
        of dicts with `x`, `y`, `label` and optional matplotlib keywords such as `color`, `ls`, `lw`,
        `marker`), and optionally `points` (dicts with `x`, `y`, `text`: labelled markers),
        `vlines`/`hlines` (lists of (position, label)), `span` ((low, high, label): a shaded band),
        `xscale`/`yscale` and `legend` (a matplotlib `loc`, or `False`).
    - `title`: the figure title; `note`: provenance and assumptions, printed under the axes.
    - `ncols`: panels per row (default: all in one row).

    **Returns:**

    The PNG's path.
    """
    path = pathlib.Path(path)
    ncols = ncols or len(specs)
    nrows = -(-len(specs) // ncols)
    width = max(4.8 * ncols, 7.5)
    fig = _figure(figsize=(width, 3.9 * nrows + 0.6))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[len(specs) :]:
        ax.set_visible(False)
    for ax, spec in zip(axes.flat, specs, strict=False):
        if "span" in spec:
            low, high, label = spec["span"]
            ax.axvspan(low, high, color="0.92", zorder=0, label=label)
        for line in spec.get("lines", []):
            style = {k: v for k, v in line.items() if k not in ("x", "y", "label")}
            ax.plot(line["x"], line["y"], label=line.get("label"), **style)
        for point in spec.get("points", []):
            ax.plot(point["x"], point["y"], "o", color=point.get("color", "k"), ms=5)
            ax.annotate(
                point["text"], (point["x"], point["y"]), xytext=(4, 3), textcoords="offset points", fontsize=7
            )
        for x, label in spec.get("vlines", []):
            ax.axvline(x, color="0.4", ls=":", lw=1, label=label)
        for i, (y, label) in enumerate(spec.get("hlines", [])):
            ax.axhline(y, color=("0.4", "C4", "C5")[i % 3], ls=("--", "-.", ":")[i % 3], lw=1, label=label)
        ax.set_xscale(spec.get("xscale", "linear"))
        ax.set_yscale(spec.get("yscale", "linear"))
        ax.set_xlabel(spec["xlabel"])
        ax.set_ylabel(spec["ylabel"])
        ax.set_title(spec.get("title", ""), fontsize=10)
        ax.grid(alpha=0.3)
        if spec.get("legend", "best") is not False:
            ax.legend(fontsize=7, loc=spec.get("legend", "best"))
    fig.suptitle(title, fontsize=11)
    if note:
        fig.text(
            0.5,
            0.005,
            textwrap.fill(note, int(19 * width)),
            ha="center",
            va="bottom",
            fontsize=6.5,
            color="0.3",
        )
    fig.tight_layout(rect=(0, 0.06 if note else 0, 1, 1))
    _save(fig, path, svg=True)
    return path


def identifiability_map(
    v_low, v_high, standard_error_n, condition, path, *, title: str, note: str = "", ellipses=None
) -> pathlib.Path:
    """How well n is pinned down by the velocity range measured: the standard error of n (and the
    condition number of JᵀJ) over (lowest, highest) velocity, with standard-error ellipses of
    (ln μ, n) for a few ranges.

    **Arguments:**

    - `v_low`, `v_high`: the grid of the lowest and highest measured velocity, m/s (1-D).
    - `standard_error_n`, `condition`: arrays of shape (len(v_low), len(v_high)), NaN where
        v_high ≤ v_low.
    - `path`: the PNG to write (an SVG beside it).
    - `ellipses`: optional {label: 2x2 covariance of (ln μ, n)}.

    **Returns:**

    The PNG's path.
    """
    path = pathlib.Path(path)
    ncols = 3 if ellipses else 2
    fig = _figure(figsize=(5.2 * ncols, 4.4))
    axes = fig.subplots(1, ncols)
    for ax, z, label in [
        (axes[0], np.log10(standard_error_n), "log10 standard error of n"),
        (axes[1], np.log10(condition), "log10 condition number of JᵀJ"),
    ]:
        mesh = ax.pcolormesh(v_high, v_low, z, shading="auto", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("highest measured velocity (m/s)")
        ax.set_ylabel("lowest measured velocity (m/s)")
        ax.set_title(label)
    if ellipses:
        ax = axes[2]
        angle = np.linspace(0, 2 * np.pi, 200)
        for name, cov in ellipses.items():
            w, v = np.linalg.eigh(np.asarray(cov))
            pts = v @ (np.sqrt(np.maximum(w, 0))[:, None] * np.stack([np.cos(angle), np.sin(angle)]))
            ax.plot(pts[0], pts[1], label=name)
        ax.set_xlabel("Δ ln μ (-)")
        ax.set_ylabel("Δ n (-)")
        ax.set_title("1-σ ellipses of (ln μ, n)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    if note:
        fig.text(0.5, 0.005, textwrap.fill(note, 180), ha="center", va="bottom", fontsize=7, color="0.3")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    _save(fig, path, svg=True)
    return path


def posterior_plot(posterior, path, *, title: str, note: str = "", velocities=None) -> pathlib.Path:
    """A corner plot of the posterior draws, with the least-squares estimate and its Gaussian 90 %
    ellipse overlaid, beside the posterior band of restitution against velocity with the data.

    **Arguments:**

    - `posterior`: a single [`Posterior`][jaxcontact.Posterior].
    - `path`: the PNG to write.
    - `title`: the figure title; `note`: a line of provenance printed under the axes.
    - `velocities`: where to draw the band, in m/s (default: from a fifth of the data's lowest
        velocity to twice its highest, so that the extrapolation shows).

    **Returns:**

    The PNG's path.
    """
    from .._inference.posterior import gaussian_ellipse

    path = pathlib.Path(path)
    names = posterior.names
    draws = np.asarray(posterior.draws).reshape(-1, len(names))
    estimate, covariance = np.asarray(posterior.estimate), np.asarray(posterior.covariance)
    p = len(names)
    fig = _figure(figsize=(5 + 3 * p, 2.6 * p + 1.2))
    grid = fig.add_gridspec(p, p + 2)
    for i in range(p):
        for j in range(i + 1):
            ax = fig.add_subplot(grid[i, j])
            if i == j:
                ax.hist(draws[:, i], bins=50, color="C0", alpha=0.7, density=True)
                sd = np.sqrt(covariance[i, i])
                if np.isfinite(sd) and sd > 0:
                    x = np.linspace(draws[:, i].min(), draws[:, i].max(), 200)
                    gauss = np.exp(-0.5 * ((x - estimate[i]) / sd) ** 2) / (sd * np.sqrt(2 * np.pi))
                    ax.plot(x, gauss, color="C3", lw=1.2, label="least squares (Gaussian)")
                ax.set_yticks([])
            else:
                ax.hist2d(draws[:, j], draws[:, i], bins=60, cmap="Blues")
                block = covariance[np.ix_([j, i], [j, i])]
                if np.all(np.isfinite(block)):
                    outline = gaussian_ellipse(estimate[[j, i]], block, 0.9)
                    ax.plot(outline[:, 0], outline[:, 1], color="C3", lw=1.2)
                ax.plot(estimate[j], estimate[i], "+", color="C3", ms=10)
            if i == p - 1:
                ax.set_xlabel(names[j])
            if j == 0 and i > 0:
                ax.set_ylabel(names[i])
    fig.axes[0].legend(fontsize=7, loc="upper left")
    band_ax = fig.add_subplot(grid[:, p:])
    _band(band_ax, posterior, velocities)
    fig.suptitle(title, fontsize=10)
    if note:
        fig.text(0.5, 0.005, textwrap.fill(note, 140), ha="center", va="bottom", fontsize=6, color="0.3")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    _save(fig, path)
    return path


def _band(ax, posterior, velocities) -> None:
    """The 5-95 % posterior band of e(v0) and its median, with the data and their range shaded."""
    mask = np.asarray(posterior.mask)
    v0, e = np.asarray(posterior.v0)[mask], np.asarray(posterior.restitution)[mask]
    sigma = np.asarray(posterior.sigma)[mask]
    if velocities is None:
        velocities = np.geomspace(0.2 * v0.min(), 2.0 * v0.max(), 40)
    band = posterior.predict(velocities)
    lo, mid, hi = np.asarray(band.restitution)
    ax.axvspan(v0.min(), v0.max(), color="0.92", zorder=0, label="the data's range")
    ax.fill_between(velocities, lo, hi, color="C0", alpha=0.3, label="posterior 5-95 %")
    ax.plot(velocities, mid, color="C0", label="posterior median")
    errors = None if np.all(np.isnan(sigma)) else sigma
    ax.errorbar(v0, e, yerr=errors, fmt="o", ms=3, capsize=2, color="k", label="data")
    ax.set_xscale("log")
    ax.set_xlabel("impact velocity $v_0$ (m/s)")
    ax.set_ylabel("coefficient of restitution $e$ (-)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
