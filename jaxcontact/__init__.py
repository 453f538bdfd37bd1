"""jaxcontact: normal impacts of spheres with DEM contact force models, in JAX.

**Float64 policy.** Importing jaxcontact changes no global JAX setting. Computations run in the
dtype of their inputs; enable float64 yourself with `jax.config.update("jax_enable_x64", True)`
(the tested default). Functions whose results are only meaningful in float64 (`reproduce`, and
`build_tables` behind `jaxcontact tables`) raise `RuntimeError` without it and change nothing
themselves; the `jaxcontact` command line, which owns its process, enables it at start.

The layers, each importing only from those above it in this list: `_util` (validation, files,
padding, powers, lookups) → `_physics` (materials, contacts, force models, the paper's tables) →
`_scaling` → `_solve` (options, the dimensionless problem, phases, results, batching) → `_master`
(master curves) → `_collide` (the `collide`/`trajectory` entry points) → `_inference`
(calibration, comparison, identifiability) → `lammps` (export to LAMMPS; public, imported on its
own: `import jaxcontact.lammps`) → `_apps` (figures, reproduction, report) → `_cli`.
"""

import importlib
from typing import TYPE_CHECKING

from ._collide import collide as collide, collide_oblique as collide_oblique, trajectory as trajectory
from ._inference.calibrate import (
    calibrate as calibrate,
    calibrate_batch as calibrate_batch,
    starting_model as starting_model,
)
from ._inference.calibration import Calibration as Calibration
from ._inference.compare import compare_models as compare_models, ModelComparison as ModelComparison
from ._inference.identifiability import (
    design_grid as design_grid,
    DesignGrid as DesignGrid,
    Identifiability as Identifiability,
    identifiability as identifiability,
)
from ._inference.oblique import (
    calibrate_oblique as calibrate_oblique,
    ObliqueCalibration as ObliqueCalibration,
)
from ._inference.oblique_posterior import (
    ObliquePosterior as ObliquePosterior,
    posterior_oblique as posterior_oblique,
)
from ._inference.posterior import Posterior as Posterior, RestitutionBand as RestitutionBand
from ._inference.priors import Prior as Prior
from ._inference.sampling import posterior as posterior, posterior_batch as posterior_batch
from ._master.build import build_tables as build_tables
from ._master.inverse import (
    damping_for_restitution as damping_for_restitution,
    fit_master as fit_master,
    MasterFit as MasterFit,
)
from ._master.tables import (
    load_tables as load_tables,
    MasterTable as MasterTable,
    MasterValues as MasterValues,
    table_metadata as table_metadata,
    TableSpec as TableSpec,
)
from ._physics.contact import Bodies as Bodies, Contact as Contact
from ._physics.friction import Friction as Friction, mindlin_stiffness as mindlin_stiffness
from ._physics.materials import (
    assumed_materials as assumed_materials,
    Material as Material,
    material as material,
    materials as materials,
)
from ._physics.measurements import (
    kharaz_measurements as kharaz_measurements,
    ObliqueMeasurements as ObliqueMeasurements,
)
from ._physics.models import (
    AbstractForceModel as AbstractForceModel,
    AbstractHertzDashpot as AbstractHertzDashpot,
    Hertz as Hertz,
    KuwabaraKono as KuwabaraKono,
    LeeHerrmann as LeeHerrmann,
    LinearSpringDashpot as LinearSpringDashpot,
    NonNewtonianDashpot as NonNewtonianDashpot,
    PowerLaw as PowerLaw,
    Tsuji as Tsuji,
)
from ._physics.paper import (
    particle_particle_parameters as particle_particle_parameters,
    particle_wall_parameters as particle_wall_parameters,
    TableParameters as TableParameters,
)
from ._scaling import elastic_max_overlap as elastic_max_overlap, Scale as Scale, scale as scale
from ._solve.batching import batch_mesh as batch_mesh
from ._solve.options import SolverOptions as SolverOptions
from ._solve.outcome import Outcome as Outcome
from ._solve.phases import solve_scaled as solve_scaled
from ._solve.problem import Scaled as Scaled, ScaledCollision as ScaledCollision
from ._solve.results import (
    Collision as Collision,
    ObliqueCollision as ObliqueCollision,
    Trajectory as Trajectory,
)
from ._solve.root import SafeNewton as SafeNewton, SafeSecant as SafeSecant
from ._util.compiled import cache_info as cache_info, CacheInfo as CacheInfo, clear_cache as clear_cache
from ._util.lookup import Lookup as Lookup
from ._util.restitution_data import (
    load_restitution as load_restitution,
    RestitutionData as RestitutionData,
    write_restitution as write_restitution,
)

__version__ = "0.1.0"

# The applications (figures, the paper's reproduction) load on first use: `import jaxcontact` then
# costs only the library's own layers (about 0.1 s less; `tests/test_cache.py` checks the import).
_LAZY = {
    "posterior_plot": "._apps.figures",
    "Check": "._apps.reproduce",
    "reproduce": "._apps.reproduce",
    "Reproduction": "._apps.reproduce",
    "reproduction_assumptions": "._apps.reproduce",
}
if TYPE_CHECKING:  # (for type checkers and the API reference, which read the source)
    from ._apps.figures import posterior_plot as posterior_plot
    from ._apps.reproduce import (
        Check as Check,
        reproduce as reproduce,
        Reproduction as Reproduction,
        reproduction_assumptions as reproduction_assumptions,
    )


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'jaxcontact' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
