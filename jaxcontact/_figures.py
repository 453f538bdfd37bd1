"""Figures: matplotlib plots of jaxcontact results (written to files, no display needed)."""

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METALS = ("SS", "LCS", "BR", "CS", "Ti", "Al")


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
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=False)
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    fig.savefig(path.with_suffix(".svg"))
    plt.close(fig)
    return path
