"""jaxcontact: normal impacts of spheres with DEM contact force models, in JAX.

Importing jaxcontact changes no global JAX setting; enable float64 yourself with
`jax.config.update("jax_enable_x64", True)` (the tested default).
"""

from ._calibrate import (
    calibrate as calibrate,
    calibrate_batch as calibrate_batch,
    Calibration as Calibration,
    compare_models as compare_models,
    ModelComparison as ModelComparison,
    starting_model as starting_model,
)
from ._collide import (
    batch_mesh as batch_mesh,
    collide as collide,
    Collision as Collision,
    elastic_max_overlap as elastic_max_overlap,
    Trajectory as Trajectory,
    trajectory as trajectory,
)
from ._contact import Contact as Contact
from ._identifiability import Identifiability as Identifiability, identifiability as identifiability
from ._master import (
    damping_for_restitution as damping_for_restitution,
    fit_master as fit_master,
    load_tables as load_tables,
    MasterFit as MasterFit,
    MasterTable as MasterTable,
)
from ._materials import (
    assumed_materials as assumed_materials,
    Material as Material,
    material as material,
    materials as materials,
    particle_particle_parameters as particle_particle_parameters,
    particle_wall_parameters as particle_wall_parameters,
    TableParameters as TableParameters,
)
from ._models import (
    AbstractForceModel as AbstractForceModel,
    Hertz as Hertz,
    KuwabaraKono as KuwabaraKono,
    LeeHerrmann as LeeHerrmann,
    LinearSpringDashpot as LinearSpringDashpot,
    NonNewtonianDashpot as NonNewtonianDashpot,
    PowerLaw as PowerLaw,
    Tsuji as Tsuji,
)
from ._reproduce import (
    Check as Check,
    reproduce as reproduce,
    Reproduction as Reproduction,
    reproduction_assumptions as reproduction_assumptions,
)
from ._restitution_data import (
    load_restitution as load_restitution,
    RestitutionData as RestitutionData,
    write_restitution as write_restitution,
)
from ._root import SafeNewton as SafeNewton
from ._solve import (
    Scaled as Scaled,
    ScaledCollision as ScaledCollision,
    solve_scaled as solve_scaled,
    SolverOptions as SolverOptions,
)

__version__ = "0.1.0"
