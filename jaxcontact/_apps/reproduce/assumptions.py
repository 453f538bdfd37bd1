"""What the reproduction assumes where the paper gives nothing: the sentences printed by the CLI and
listed in the report, and the numbers behind them."""

FIG2_V0 = 1.0
"""The impact velocity of Fig. 2, in m/s (assumed: the paper does not state it)."""
FIG2_LEVELS = (0.9, 0.7, 0.5, 0.3)
"""The damped restitution levels of Fig. 2 (dimensionless); the elastic e = 1 is drawn as well."""
FIG11_V0 = 0.5
"""The impact velocity of Fig. 11, in m/s (assumed: inside every Table 2 range)."""
LE_VMIN = 0.02
"""The lower end of lead's Table 2 velocity range, in m/s (assumed: brass's)."""
FIT_POINTS = 12
"""Velocities per Table 2 restitution curve the KK/TS stand-ins are calibrated to."""

ASSUMPTIONS = (
    "Particle/particle spheres (Figs. 2, 5, 6, 11, 12): the paper gives no sizes or elastic constants "
    "(it cites Kruggel-Emden et al. 2007). We assume 1-inch (25.4 mm) spheres; SS, BR and Al take the "
    "Table 1 constants of the same-named alloys, lead (LE) handbook values E = 16 GPa, nu = 0.44, "
    "rho = 11340 kg/m^3 (data/assumed_properties.csv).",
    "KK and TS parameters (Figs. 2, 5, 6, 11, 12): the paper does not give the ones it compared with. "
    "Our stand-ins are KK and TS damping constants calibrated (jaxcontact.calibrate_batch, minimising the "
    "paper's terminal-velocity misfit) to the non-Newtonian model's Table 2 restitution curve over the "
    f"same velocity range, {FIT_POINTS} points. For Fig. 2 "
    f"they are calibrated to a single restitution level at v0 = {FIG2_V0:g} m/s.",
    f"Lead's Table 2 velocity range has no lower end; we use {LE_VMIN:g} m/s (brass's).",
    "Polypropylene (Fig. 10): the paper gives 4 mm and about 48 HV but no elastic constants or density; "
    "we assume E = 1.5 GPa, nu = 0.42, rho = 905 kg/m^3.",
    f"Fig. 2 and Fig. 11 velocities are not stated in the paper; we use {FIG2_V0:g} m/s (Fig. 2) and "
    f"{FIG11_V0:g} m/s (Fig. 11, inside every Table 2 range).",
)
"""The assumptions, one sentence each."""

ASSUMED_NOTE = "Particle/particle sphere properties and the KK/TS parameters are ASSUMPTIONS (see report)."
"""The provenance line under every particle/particle figure."""


def reproduction_assumptions() -> tuple[str, ...]:
    """What [`reproduce`][jaxcontact.reproduce] assumes where the paper gives nothing.

    **Returns:**

    One sentence per assumption (sphere sizes and constants, the KK/TS stand-ins, velocities the
    paper does not state), in the order the report lists them.
    """
    return ASSUMPTIONS
