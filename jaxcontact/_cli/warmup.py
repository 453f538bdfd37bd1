"""`jaxcontact warmup`: fill the compiled-executable cache for the common entry points."""

import importlib.resources
import time

import jax
import numpy as np

from .._collide import collide
from .._inference.calibrate import calibrate, starting_model
from .._physics.contact import Contact
from .._physics.materials import materials
from .._physics.models import (
    Hertz,
    KuwabaraKono,
    LeeHerrmann,
    LinearSpringDashpot,
    NonNewtonianDashpot,
    Tsuji,
)
from .._util.compiled import cache_info
from .._util.files import data_file
from .._util.restitution_data import load_restitution

EXAMPLE = "example_LCS_on_SS_generated_from_table3.csv"
MODELS = (NonNewtonianDashpot, KuwabaraKono, Tsuji, LeeHerrmann)


def add_parser(subparsers) -> None:
    warmup = subparsers.add_parser(
        "warmup",
        help="compile the common entry points once, into the cache of compiled executables",
        description="Compile collide for each model class (up to 128 velocities a call; on the ODE path "
        "and on the master tables), calibrate by "
        "'lm' and 'optax' (the non-Newtonian dashpot, and the one-parameter models, which share one "
        "compilation) and by 'master', for datasets of up to 16 points, in float64, and keep the "
        "executables in jaxcontact's cache (see 'jaxcontact cache info'), so that later processes "
        "answer without compiling. Minutes once; seconds when the cache is already full.",
    )
    warmup.set_defaults(func=run)


def _cases():
    """(label, thunk) of every call to warm up, on the bundled example (generated from Table 3)."""
    with importlib.resources.as_file(data_file(EXAMPLE)) as path:
        data = load_restitution(path)
    mats = materials()
    contact = Contact.sphere_wall(mats["LCS"], mats["SS"])
    v0, e = np.asarray(data.v0), np.asarray(data.restitution)
    starts = {cls: starting_model(cls, contact, v0, e) for cls in MODELS}
    cases = [
        (f"collide, {cls.__name__}", lambda m=m: collide(m, contact, v0).restitution)
        for cls, m in starts.items()
    ]
    # (No starting rule serves the linear spring-dashpot: any stiffness and damping compile the same.)
    linear = LinearSpringDashpot(1e5, 0.3)  # N/m, N s/m
    cases.append(("collide, LinearSpringDashpot", lambda: collide(linear, contact, v0).restitution))
    cases.append(("collide, Hertz", lambda: collide(Hertz(), contact, v0).restitution))
    cases += [
        (f"collide master, {cls.__name__}", lambda m=m: collide(m, contact, v0, method="master").restitution)
        for cls, m in starts.items()
    ]
    for method in ("lm", "optax"):
        for cls in (NonNewtonianDashpot, KuwabaraKono):
            label = f"calibrate {method}, {cls.__name__}"
            cases.append(
                (label, lambda m=starts[cls], k=method: calibrate(m, contact, v0, e, method=k).params)
            )
    cases.append(
        (
            "calibrate master, NonNewtonianDashpot",
            lambda: calibrate(starts[NonNewtonianDashpot], contact, v0, e, method="master").params,
        )
    )
    return cases


def run(args) -> int:
    """Run every case, with a progress line each: its time, and whether it was compiled or loaded."""
    cases = _cases()
    total = time.perf_counter()
    for i, (label, thunk) in enumerate(cases, 1):
        before = cache_info()
        print(f"[{i}/{len(cases)}] {label} ...", end="", flush=True)
        start = time.perf_counter()
        jax.block_until_ready(thunk())
        after = cache_info()
        how = (
            "compiled"
            if after.compiled > before.compiled
            else "loaded"
            if after.loaded > before.loaded
            else "in memory"
        )
        print(f" {time.perf_counter() - start:.1f} s ({how})", flush=True)
    info = cache_info()
    where = (
        "off (JAXCONTACT_CACHE_DIR is empty)"
        if info.directory is None
        else f"{info.directory}, {info.entries} entries"
    )
    print(f"warm-up done in {time.perf_counter() - total:.0f} s; cache: {where}")
    return 0
