"""Fig. 8: low carbon steel on the SS plate (Table 1 properties), one Table 3 parameter varied:
(a) μ at n = 1.72, (b) n at μ = 1.35e5."""

import pathlib

import equinox as eqx
import numpy as np

from ..._util.files import write_csv
from ..figures import panels
from .measures import crossing, files, long_columns, r_squared, trend, word
from .result import Check
from .rows import Series
from .stages import FIG8A_MU, FIG8B_N, LCS, Stages

FIGURE, STEM = "Fig. 8", "fig08"
TITLE = "LCS on the plate: (a) mu varied at n = 1.72, (b) n varied at mu = 1.35e5"
CLAIM = (
    "Smaller mu is more elastic; e does not depend on v0 at n = 0.4, rises below and falls above it; "
    "n ≈ 1.5 gives a nearly linear decrease; for large n collisions are nearly elastic below "
    "v_y ≈ 1.3 m/s and dissipative above."
)
ASSUMES = ""
V_Y = 1.3
"""The paper's v_y, in m/s."""
CROSSING_RANGE = (1.1, 1.5)
"""Where (m/s) the large-n curves must cross to agree with the paper's v_y."""


class Crossing(eqx.Module):
    """Where the curves of two successive large n, `n_low` and `n_high`, cross: at `v0` (m/s)."""

    n_low: float
    n_high: float
    v0: float


class Fig08Values(eqx.Module):
    """What Fig. 8 measures.

    **Fields:**

    - `mu`, `mu_curves`: (a) the values of μ (N m⁻¹ (m/s)^-n) and their curves.
    - `n`, `n_curves`: (b) the values of n and their curves; `invariance`: n = 0.4 over 0.01-10 m/s.
    - `v_at_1_3`: the grid velocity nearest `V_Y` (m/s); `e_at_1_3`: (a) e there, per μ.
    - `slope_low_high`: (a) de/dv0 (s/m) at 0.3 and 2.6 m/s, for the largest μ.
    - `trend`: (b) the sign of de/dv0 per n (+1, -1, 0, NaN if not monotone).
    - `spread_n04`: max - min of e at n = 0.4 over 0.01-10 m/s.
    - `r2_n15`: R² of a straight line through e over 0.8-2.6 m/s at n = 1.5.
    - `crossings`: one `Crossing` per pair of successive n ≥ 1.5.
    """

    mu: tuple[float, ...]
    mu_curves: tuple[Series, ...]
    n: tuple[float, ...]
    n_curves: tuple[Series, ...]
    invariance: Series
    v_at_1_3: float
    e_at_1_3: tuple[float, ...]
    slope_low_high: tuple[float, float]
    trend: tuple[float, ...]
    spread_n04: float
    r2_n15: float
    crossings: tuple[Crossing, ...]


def measure(stages: Stages) -> Fig08Values:
    """The ordering in μ, the trends in n, the invariance at n = 0.4, the linearity at n = 1.5 and
    the crossings of the large-n curves.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig08Values` (floats and numpy arrays, SI units).
    """
    v = stages.setup.v_wide
    at13 = int(np.argmin(np.abs(v - V_Y)))
    low, high = int(np.argmin(np.abs(v - 0.3))), int(np.argmin(np.abs(v - 2.6)))
    mu_curves = tuple(stages.mu_varied(mu) for mu in FIG8A_MU)
    e8b = {n: stages.n_varied(n).restitution for n in FIG8B_N}
    slope = np.gradient(mu_curves[-1].restitution, v)
    in_range = (v >= 0.8) & (v <= 2.6)
    large = [n for n in FIG8B_N if n >= 1.5]
    return Fig08Values(
        mu=FIG8A_MU,
        mu_curves=mu_curves,
        n=FIG8B_N,
        n_curves=tuple(stages.n_varied(n) for n in FIG8B_N),
        invariance=stages.invariance(),
        v_at_1_3=float(v[at13]),
        e_at_1_3=tuple(float(c.restitution[at13]) for c in mu_curves),
        slope_low_high=(float(slope[low]), float(slope[high])),
        trend=tuple(trend(v, e) for e in e8b.values()),
        spread_n04=float(np.ptp(stages.invariance().restitution)),
        r2_n15=r_squared(v[in_range], e8b[1.5][in_range]),
        crossings=tuple(
            Crossing(a, b, crossing(v, e8b[a], e8b[b])) for a, b in zip(large, large[1:], strict=False)
        ),
    )


def verdict(values: Fig08Values) -> tuple[str, str]:
    """Agrees if all four statements hold: e at `V_Y` falls as μ grows; e rises with v0 below
    n = 0.4 and falls above; e varies by under 1e-6 at n = 0.4; R² > 0.99 at n = 1.5; and the
    large-n curves cross within `CROSSING_RANGE`.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    n_signs = zip(values.n, values.trend, strict=True)
    tests = (
        ("mu ordering", bool(np.all(np.diff(values.e_at_1_3) < 0))),
        ("trend signs", all((s == 1) if n < 0.4 else (s == -1) if n > 0.4 else True for n, s in n_signs)),
        ("n = 0.4 invariance", values.spread_n04 < 1e-6),
        ("linearity at n = 1.5", values.r2_n15 > 0.99),
        (
            "the crossing near 1.3 m/s",
            all(CROSSING_RANGE[0] <= c.v0 <= CROSSING_RANGE[1] for c in values.crossings),
        ),
    )
    if all(good for _, good in tests):
        return "agrees", (
            "All four statements hold. The large-n curves all cross near the velocity shown: below it a "
            "larger n is more elastic, above it more dissipative, which is the paper's v_y."
        )
    return "differs", "Not every statement holds: " + ", ".join(s for s, good in tests if not good)


def check(values: Fig08Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 8 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    measured = [
        (
            f"(a) e at {values.v_at_1_3:.2f} m/s for mu = " + ", ".join(f"{m:.3g}" for m in values.mu),
            ", ".join(f"{x:.4f}" for x in values.e_at_1_3),
        ),
        (
            "(a) de/dv0 at 0.3 and 2.6 m/s, mu = 1e6 (s/m)",
            f"{values.slope_low_high[0]:.3f}, {values.slope_low_high[1]:.3f}",
        ),
        ("(b) spread of e over 0.01-10 m/s at n = 0.4", f"{values.spread_n04:.1e}"),
        (
            "(b) trend per n",
            ", ".join(f"{n:g}: {word(s)}" for n, s in zip(values.n, values.trend, strict=True)),
        ),
        ("(b) R² of a straight line over 0.8-2.6 m/s, n = 1.5", f"{values.r2_n15:.5f}"),
        (
            "(b) velocity where the curves of successive n cross (m/s), n = "
            + ", ".join(f"{c.n_low:g}/{c.n_high:g}" for c in values.crossings),
            ", ".join(f"{c.v0:.3f}" for c in values.crossings),
        ),
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig08Values, out: pathlib.Path) -> None:
    """Write `figures/fig08.png` (+ SVG) and `data/fig08.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    by_n = dict(zip(values.n, values.n_curves, strict=True))
    axes = dict(xlabel="impact velocity $v_0$ (m/s)", ylabel="coefficient of restitution $e$ (-)")
    a = dict(
        title="(a) n = 1.72, mu varied",
        **axes,
        lines=[
            dict(x=c.v0, y=c.restitution, label=f"mu = {mu:.3g}" + (" (Table 3)" if mu == LCS[0] else ""))
            for mu, c in zip(values.mu, values.mu_curves, strict=True)
        ],
        span=(0.8, 2.6, "range fitted in the paper"),
        legend="lower left",
    )
    b = dict(
        title="(b) mu = 1.35e5, n varied",
        **axes,
        lines=[
            dict(
                x=c.v0,
                y=c.restitution,
                label=f"n = {n:g}",
                lw=2.2 if n in (0.4, 1.5) else 1.2,
                color={0.4: "b", 1.5: "r"}.get(n, f"C{i % 10}"),
            )
            for i, (n, c) in enumerate(by_n.items())
        ],
        vlines=[(V_Y, "$v_y$ ≈ 1.3 m/s (paper)")],
        points=[
            dict(x=x.v0, y=float(np.interp(x.v0, by_n[x.n_low].v0, by_n[x.n_low].restitution)), text="")
            for x in values.crossings
        ],
        legend="lower left",
    )
    panels(
        out / "figures/fig08.png",
        [a, b],
        title="Fig. 8: low carbon steel on the SS plate (Table 1 properties), one parameter varied",
        note="Curves computed from Table 3's LCS parameters (mu = 1.35e5, n = 1.72) with one of them varied. "
        "The paper's points for other particle sizes are not in the paper and are not shown.",
    )
    curves = [(f"a mu={mu:g}", c) for mu, c in zip(values.mu, values.mu_curves, strict=True)]
    curves += [(f"b n={n:g}", c) for n, c in by_n.items()] + [("n=0.4 invariance", values.invariance)]
    write_csv(
        out / "data/fig08.csv",
        long_columns(curves, ("restitution",)),
        "Fig. 8: LCS on the SS plate, restitution with mu (a) or n (b) varied, computed from Table 3.",
    )
