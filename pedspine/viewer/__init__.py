"""A 3-D browser view of a model, its muscles, loads and spinal compression (meshcat).

:func:`build_scene` (no meshcat needed) describes what is drawn; :func:`show`, :func:`animate`,
:func:`static_html` and :func:`write_html` draw it with meshcat (``pip install
'pedspine[viewer]'``).
"""

from .meshcat_view import AnimationFrame, animate, show, static_html, write_html
from .objects import LegendItem, Scene, SceneObject
from .scene import build_scene

__all__ = [
    "AnimationFrame",
    "LegendItem",
    "Scene",
    "SceneObject",
    "animate",
    "build_scene",
    "show",
    "static_html",
    "write_html",
]
