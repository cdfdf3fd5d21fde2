"""pedspine: musculoskeletal full-body models of children and adolescents with a fully
articulated thoracolumbar spine, and the analytics to use them (Pinocchio + ProxQP).

Data flows from ``tables/`` and ``urdf/`` (found through :mod:`pedspine.data`) through the
OpenSim importer (:mod:`pedspine.osim`), the model (:mod:`pedspine.model`), the muscle
geometry and capacity (:mod:`pedspine.muscle_geometry`, :mod:`pedspine.muscle_capacity`),
inverse dynamics and static optimisation (:mod:`pedspine.inverse_dynamics`,
:mod:`pedspine.static_optimization`) to the spinal loads (:mod:`pedspine.spinal_loads`,
:mod:`pedspine.disc_mechanics`).
"""

__version__ = "0.1.0"

from .exceptions import (
    InvalidValueError,
    ModelMismatchError,
    OsimImportError,
    PedspineError,
    SidecarError,
    UnknownNameError,
    UnsupportedElementError,
)
from .model import Model

__all__ = [
    "InvalidValueError",
    "Model",
    "ModelMismatchError",
    "OsimImportError",
    "PedspineError",
    "SidecarError",
    "UnknownNameError",
    "UnsupportedElementError",
    "__version__",
]
