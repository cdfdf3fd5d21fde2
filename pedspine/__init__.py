"""pedspine: musculoskeletal full-body models of children and adolescents with a fully
articulated thoracolumbar spine, and the analytics to use them (Pinocchio + ProxQP).

Data flows from ``tables/`` and ``urdf/`` (found through :mod:`pedspine.data`) through the
OpenSim importer (:mod:`pedspine.osim`), the model (:mod:`pedspine.model`) and the muscle
geometry (:mod:`pedspine.muscle_paths`).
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
    UnsupportedModelError,
)

__all__ = [
    "InvalidValueError",
    "ModelMismatchError",
    "OsimImportError",
    "PedspineError",
    "SidecarError",
    "UnknownNameError",
    "UnsupportedElementError",
    "UnsupportedModelError",
    "__version__",
]
