"""Learning: the E2E imitation network, its training, the forward-heatmap costmap
(``CostmapExtractor``), LRP backward heatmaps and the bundled weights. Imports torch, so
``import airl`` does not import this package until it is used."""

from airl.learning.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from airl.learning.network import DEPTHS, LAYERS, PRESETS, NetConfig, PanNet

__all__ = ["CheckpointError", "DEPTHS", "LAYERS", "NetConfig", "PRESETS", "PanNet", "load_checkpoint", "save_checkpoint"]
