"""The controllers' names before the one image-space controller on costmap sources: each
still builds its controller, with a ``DeprecationWarning`` that names today's spelling.
They go in a later release."""

from __future__ import annotations

import warnings
from typing import Any


def _warn(old: str, new: str) -> None:
    warnings.warn(f"{old} is deprecated; use {new}", DeprecationWarning, stacklevel=3)


def AirlController(extractor: Any = None, mppi_config: Any = None, torch_threads: int | None = 1, **kwargs: Any):
    """Deprecated: ``ImageMppiController(ExtractorSource(extractor), name="airl", ...)``, or
    ``make_controller("airl")``."""
    from airl.control.controllers import ImageMppiController
    from airl.control.sources import ExtractorSource

    _warn("AirlController", 'make_controller("airl") or ImageMppiController(ExtractorSource(...))')
    source = ExtractorSource(extractor, torch_threads=torch_threads)
    return ImageMppiController(source, name="airl", mppi_config=mppi_config, **kwargs)


def AcpController(acp: Any = "pretrained", mppi_config: Any = None, torch_threads: int | None = 1, **kwargs: Any):
    """Deprecated: ``ImageMppiController(AcpSource(acp), name="acp", ...)``, or
    ``make_controller("acp")``."""
    from airl.control.controllers import ImageMppiController
    from airl.control.sources import AcpSource

    _warn("AcpController", 'make_controller("acp") or ImageMppiController(AcpSource(...))')
    return ImageMppiController(AcpSource(acp, torch_threads=torch_threads), name="acp", mppi_config=mppi_config, **kwargs)


def OracleController(track: Any, mppi_config: Any = None, camera: Any = None, **kwargs: Any):
    """Deprecated: ``ImageMppiController(TrueCostmapSource(track), name="oracle", ...)``, or
    ``make_controller("oracle", track)``."""
    from airl.control.controllers import ImageMppiController
    from airl.control.sources import TrueCostmapSource

    _warn("OracleController", 'make_controller("oracle", track) or ImageMppiController(TrueCostmapSource(track))')
    return ImageMppiController(TrueCostmapSource(track, camera=camera), name="oracle", camera=camera, mppi_config=mppi_config,
                               **kwargs)


NAMES = ("AirlController", "AcpController", "OracleController")
