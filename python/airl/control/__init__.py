"""Control: the controllers (AIRL, E2E IL, the map expert) behind one interface, and the 50 Hz
drive loop."""

from airl.control.controllers import (
    METHODS,
    OBSERVATION_KEYS,
    SAFE_STOP,
    AcpController,
    AirlController,
    E2EController,
    ExpertController,
    ObservationError,
    OracleController,
    body_state,
    check_observation,
    make_controller,
)
from airl.control.loop import drive

__all__ = [
    "METHODS", "OBSERVATION_KEYS", "SAFE_STOP", "AcpController", "AirlController", "E2EController", "ExpertController",
    "ObservationError", "OracleController", "body_state", "check_observation", "drive", "make_controller",
]
