"""The script a user would write instead of `jaxcontact fit` (issue 14, item 4): fit (log μ, n) of
the non-Newtonian dashpot to the bundled example (data/example_LCS_on_SS_generated_from_table3.csv,
generated from Table 3, not measured) with `scipy.optimize.least_squares` over `solve_ivp`
(DOP853, terminal event at separation, rtol 1e-10 so that finite differences of the solves are
meaningful), from the same start as `jaxcontact fit`. Prints the fit and its wall time.

Run: `.venv/bin/python benchmarks/scipy_fit.py`
"""

import math
import pathlib
import time

T0 = time.perf_counter()
from _scipy_route import restitution  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parent.parent / "data" / "example_LCS_on_SS_generated_from_table3.csv"


def main():
    import jaxcontact as jc  # only for the same contact and start as the CLI; the fit is scipy's

    mats = jc.materials()
    contact = jc.Contact.sphere_wall(mats["LCS"], mats["SS"])
    mass, stiffness = float(contact.mass), float(contact.hertz_stiffness)
    data = np.loadtxt(DATA, delimiter=",", comments="#", skiprows=5)
    v0, e = data[:, 0], data[:, 1]
    start = jc.starting_model(jc.NonNewtonianDashpot, contact, v0, e)

    def residuals(theta):
        mu, n = math.exp(theta[0]), theta[1]
        model = [restitution(mass, stiffness, 4 * math.pi * mu, n, v)[0] for v in v0]
        return np.array(model) - e

    t = time.perf_counter()
    fit = least_squares(residuals, [math.log(float(start.mu)), float(start.n)], x_scale=[1.0, 0.1])
    mu, n = math.exp(fit.x[0]), fit.x[1]
    print(f"scipy least_squares: mu = {mu:.6g} Pa s^n, n = {n:.6g}, {fit.nfev} evaluations")
    print(f"fit {time.perf_counter() - t:.1f} s, wall {time.perf_counter() - T0:.1f} s")


if __name__ == "__main__":
    main()
