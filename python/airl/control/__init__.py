"""Control: the controllers behind one interface, their costmap sources, the method registry,
and the 50 Hz drive loop."""

from airl.control.controllers import SAFE_STOP, E2EController, ExpertController, ImageMppiController
from airl.control.observation import OBSERVATION_KEYS, ObservationError, body_state, check_observation
from airl.control.loop import drive
from airl.control.methods import METHODS, Method, make_controller, parse_method, register
from airl.control.sources import AcpSource, CostmapSource, ExtractorSource, RingCorridorSource, TrueCostmapSource

__all__ = [
    "METHODS", "OBSERVATION_KEYS", "SAFE_STOP", "AcpSource", "CostmapSource", "E2EController", "ExpertController",
    "ExtractorSource", "ImageMppiController", "Method", "ObservationError", "RingCorridorSource", "TrueCostmapSource",
    "body_state", "check_observation", "drive", "make_controller", "parse_method", "register",
]


def __getattr__(name: str):
    # The controllers' old names, each with a DeprecationWarning (airl.control.deprecated).
    import importlib

    deprecated = importlib.import_module("airl.control.deprecated")
    if name in deprecated.NAMES:
        return getattr(deprecated, name)
    raise AttributeError(f"module 'airl.control' has no attribute {name!r}")
