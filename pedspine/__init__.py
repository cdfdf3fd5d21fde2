"""pedspine: musculoskeletal full-body models of children and adolescents with a fully
articulated thoracolumbar spine, and the analytics to use them (Pinocchio + ProxQP).

Data flows from ``tables/`` and ``urdf/`` (found through :mod:`pedspine.data`) through the
OpenSim importer (:mod:`pedspine.osim`), the model (:mod:`pedspine.model`), the per-frame state
(:mod:`pedspine.frame`), the muscles (:mod:`pedspine.muscles`: paths, geometry, capacity) and
the statics (:mod:`pedspine.statics`: loads, inverse dynamics, static optimisation, spinal
loads, disc mechanics).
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
