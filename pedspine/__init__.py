"""pedspine: musculoskeletal full-body models of children and adolescents with a fully
articulated thoracolumbar spine, and the analytics to use them (Pinocchio + ProxQP).

Data flows from ``tables/`` and ``urdf/`` (found through :mod:`pedspine.data`) through the
OpenSim importer (:mod:`pedspine.osim`), the model (:mod:`pedspine.model`), the per-frame state
(:mod:`pedspine.frame`), the muscles (:mod:`pedspine.muscles`: paths, geometry, capacity) and
the statics (:mod:`pedspine.statics`: loads, inverse dynamics, static optimisation, spinal
loads, disc mechanics).
"""

from typing import TYPE_CHECKING

from .exceptions import (
    ImplausibleSizeError,
    InvalidValueError,
    ModelMismatchError,
    OsimImportError,
    PedspineError,
    SidecarError,
    UnknownNameError,
    UnsupportedElementError,
)
from .lazy import lazy_attributes
from .version import __version__

#: Where each public name is defined. They are imported on first use (PEP 562), so that
#: ``import pedspine`` (and ``pedspine --help``, ``--version``) does not import Pinocchio,
#: scipy or pandas.
LAZY = {
    "CoordinateReserves": ".statics.reserves",
    "Frame": ".frame",
    "HeldMass": ".statics.loads",
    "IntervertebralLoad": ".statics.spinal_loads",
    "LeastReserve": ".statics.least_reserve",
    "LoadPaths": ".statics.load_paths",
    "Model": ".model",
    "MuscleCapacity": ".muscles.capacity",
    "MuscleGeometry": ".muscles.geometry",
    "PointActuator": ".statics.reserves",
    "PointForce": ".statics.loads",
    "PureMoment": ".statics.loads",
    "SpinalLoads": ".statics.spinal_loads",
    "StaticOptimization": ".statics.static_optimization",
    "StaticOptimizationResult": ".statics.result",
    "intervertebral_loads": ".statics.spinal_loads",
    "inverse_dynamics": ".statics.inverse_dynamics",
    "least_reserve": ".statics.least_reserve",
    "load_model": ".models.load",
    "load_paths": ".statics.load_paths",
}

if TYPE_CHECKING:  # what the lazy names are, for type checkers and editors
    from .frame import Frame
    from .model import Model
    from .models.load import load_model
    from .muscles.capacity import MuscleCapacity
    from .muscles.geometry import MuscleGeometry
    from .statics.inverse_dynamics import inverse_dynamics
    from .statics.least_reserve import LeastReserve, least_reserve
    from .statics.load_paths import LoadPaths, load_paths
    from .statics.loads import HeldMass, PointForce, PureMoment
    from .statics.reserves import CoordinateReserves, PointActuator
    from .statics.result import StaticOptimizationResult
    from .statics.spinal_loads import IntervertebralLoad, SpinalLoads, intervertebral_loads
    from .statics.static_optimization import StaticOptimization


__getattr__, __dir__ = lazy_attributes(__name__, LAZY, globals())


__all__ = [
    "CoordinateReserves",
    "Frame",
    "HeldMass",
    "ImplausibleSizeError",
    "IntervertebralLoad",
    "InvalidValueError",
    "LeastReserve",
    "LoadPaths",
    "Model",
    "ModelMismatchError",
    "MuscleCapacity",
    "MuscleGeometry",
    "OsimImportError",
    "PedspineError",
    "PointActuator",
    "PointForce",
    "PureMoment",
    "SidecarError",
    "SpinalLoads",
    "StaticOptimization",
    "StaticOptimizationResult",
    "UnknownNameError",
    "UnsupportedElementError",
    "__version__",
    "intervertebral_loads",
    "inverse_dynamics",
    "least_reserve",
    "load_model",
    "load_paths",
]
