"""The ACP baseline (Drews et al. 2019, "Vision-based high-speed driving with a deep dynamic
observer"): a network trained to predict the costmap directly from the camera image, with
the simulator's ground-truth costmaps as labels. MPPI then plans on its output.

As in ACP: a convolutional encoder, a recurrent ConvLSTM over the frame sequence, a
softmax spatial attention, and a decoder to a costmap at image resolution.

Simplified, and written down: the encoder is three strided convs (not ACP's larger
backbone); attention is one softmax over the 20x16 positions that reweights the ConvLSTM
state (ACP attends in its recurrent core the same way); the label is the renderer's
per-pixel class (1 = border or off-track, 0 = drivable or sky) instead of a costmap
projected from a GPS map; training sequences are 4 consecutive frames.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

from airl.learning.checkpoint import CheckpointError, _stem, _write_atomic, load_optimizer, load_tensors, optimizer_tensors, save_tensors
from airl.learning.train import fit_epoch

FORMAT = "airl-acp"


class AcpNet(nn.Module):
    def __init__(self, width: int = 8):
        super().__init__()
        if not 1 <= width <= 256:
            raise ValueError(f"width: expected 1..256 channels, got {width}")
        self.width = w = width
        self.enc = nn.Sequential(
            nn.Conv2d(3, w, 5, stride=2, padding=2), nn.ReLU(),
            nn.Conv2d(w, 2 * w, 3, stride=2, padding=1), nn.ReLU(),
            nn.Conv2d(2 * w, 4 * w, 3, stride=2, padding=1), nn.ReLU(),
        )
        self.hidden = h = 2 * w
        self.lstm = nn.Conv2d(4 * w + h, 4 * h, 3, padding=1)  # gates i, f, o, g
        self.attention = nn.Conv2d(h, 1, 1)
        self.dec = nn.Sequential(
            nn.ConvTranspose2d(h, 2 * w, 4, stride=2, padding=1), nn.ReLU(),
            nn.ConvTranspose2d(2 * w, w, 4, stride=2, padding=1), nn.ReLU(),
            nn.ConvTranspose2d(w, 1, 4, stride=2, padding=1),
        )

    @staticmethod
    def normalize(images: torch.Tensor) -> torch.Tensor:
        """uint8 (..., H, W, 3) -> float (..., 3, H, W)."""
        x = images.float() * (1.0 / 255.0) - 0.5
        return x.movedim(-1, -3) / 0.25

    def step(self, images: torch.Tensor, state=None):
        """One frame (N, H, W, 3) uint8 -> costmap logits (N, H, W) and the new state."""
        f = self.enc(self.normalize(images))
        n, _, hh, ww = f.shape
        if state is None:
            z = f.new_zeros(n, self.hidden, hh, ww)
            state = (z, z)
        h, c = state
        i, fg, o, g = self.lstm(torch.cat([f, h], 1)).chunk(4, 1)
        c = torch.sigmoid(fg) * c + torch.sigmoid(i) * torch.tanh(g)
        h = torch.sigmoid(o) * torch.tanh(c)
        att = torch.softmax(self.attention(h).flatten(1), dim=1).view(n, 1, hh, ww) * (hh * ww)
        return self.dec(h * att)[:, 0], (h, c)

    def forward(self, sequence: torch.Tensor) -> torch.Tensor:
        """(N, T, H, W, 3) uint8 -> logits (N, T, H, W)."""
        state, out = None, []
        for t in range(sequence.shape[1]):
            logits, state = self.step(sequence[:, t], state)
            out.append(logits)
        return torch.stack(out, 1)


def ground_truth_costmaps(root: str | Path, progress: bool = True) -> np.ndarray:
    """The labels: per frame, 1 where the renderer says border or off-track."""
    from airl.data.format import DatasetReader
    from airl.learning.analysis import logged_labels
    from airl.sim.labels import true_costmap

    reader = DatasetReader(root)
    return true_costmap(logged_labels(reader.field("state"), reader.field("track"), progress)).astype(np.uint8)


def train_acp(data: str | Path, out: str | Path, epochs: int = 4, seq_len: int = 4, batch_size: int = 16, lr: float = 1e-3,
              width: int = 8, seed: int = 0, progress: bool = True) -> dict:
    """Trains ACP on one dataset (Track A for the paper's comparison); resumable per epoch."""
    from airl.data.format import DatasetReader

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    config = {"data": str(data), "epochs": epochs, "seq_len": seq_len, "batch_size": batch_size, "lr": lr, "width": width, "seed": seed}
    state_path = out / "acp_state.json"
    state = json.loads(state_path.read_text()) if state_path.exists() else {"config": config, "epoch": 0, "history": []}
    if {k: v for k, v in state["config"].items() if k != "epochs"} != {k: v for k, v in config.items() if k != "epochs"}:
        raise ValueError(f"{out}: holds an ACP run with other settings; use a new folder")
    reader = DatasetReader(data)
    images = torch.from_numpy(reader.field("image"))
    labels = torch.from_numpy(ground_truth_costmaps(data, progress)).float()
    episode, step = reader.field("episode"), reader.field("step")
    held = np.unique(episode)[-1]
    # Sequence starts: seq_len consecutive steps of one episode, outside the held-out one.
    ok = np.array([i + seq_len <= len(episode) and episode[i + seq_len - 1] == episode[i] and step[i + seq_len - 1] == step[i] + seq_len - 1 for i in range(len(episode))])
    starts = np.flatnonzero(ok & (episode != held))[::seq_len]
    val_starts = np.flatnonzero(ok & (episode == held))[::seq_len * 8]
    torch.manual_seed(seed)
    net = AcpNet(width)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    if state["epoch"] > 0:
        # The files the last commit named (older runs named none: the fixed names).
        net.load_state_dict(load_tensors(out / state.get("weights", "acp.safetensors")))
        load_optimizer(opt, load_tensors(out / state.get("optimizer", "acp_optimizer.safetensors")))
        _acp_copies(out, state, width, config)
    idx = torch.arange(seq_len)

    def batch(s):
        j = torch.from_numpy(s)[:, None] + idx
        return images[j], labels[j]

    loss_fn = nn.BCEWithLogitsLoss()
    for epoch in range(state["epoch"], epochs):
        g = torch.Generator().manual_seed(seed * 1000 + epoch)
        torch.manual_seed(seed * 1000 + epoch)
        perm = starts[torch.randperm(len(starts), generator=g).numpy()]
        net.train()
        t0 = time.perf_counter()

        def bce(b: int, perm: np.ndarray = perm) -> torch.Tensor:
            x, y = batch(perm[b * batch_size : (b + 1) * batch_size])
            return loss_fn(net(x), y)

        losses = fit_epoch(opt, bce, math.ceil(len(perm) / batch_size), f"acp epoch {epoch + 1}/{epochs}", progress)
        net.eval()
        with torch.inference_mode():
            vl = [float(loss_fn(net(x), y)) for x, y in (batch(val_starts[k : k + 32]) for k in range(0, len(val_starts), 32))]
        rec = {"epoch": epoch + 1, "train_bce": float(np.mean(losses)), "val_bce": float(np.mean(vl)) if vl else float("nan"), "seconds": time.perf_counter() - t0}
        # The epoch's own files, then the one record naming them (the commit), then the
        # copies a resume rebuilds from it.
        weights, optimizer = f"acp-epoch-{epoch + 1:03d}.safetensors", f"acp-optimizer-{epoch + 1:03d}.safetensors"
        save_tensors(out / weights, net.state_dict(), {"format": FORMAT})
        save_tensors(out / optimizer, optimizer_tensors(opt))
        state = {**state, "history": state["history"] + [rec], "epoch": epoch + 1, "weights": weights, "optimizer": optimizer}
        _write_atomic(state_path, json.dumps(state, indent=1).encode())
        _acp_copies(out, state, width, config)
        if progress:
            print(f"acp epoch {epoch + 1}/{epochs}: train BCE {rec['train_bce']:.4f}  val BCE {rec['val_bce']:.4f}  ({rec['seconds']:.0f} s)", flush=True)
    return state


def _acp_copies(out: Path, state: dict, width: int, config: dict) -> None:
    """``acp.safetensors`` plus ``acp.json`` as copies of the committed epoch; older epoch
    files go."""
    if "weights" not in state:
        return
    _write_atomic(out / "acp.safetensors", (out / state["weights"]).read_bytes())
    _write_atomic(out / "acp.json", json.dumps({"format": FORMAT, "width": width, "info": {**config, **state["history"][-1]}}, indent=1).encode())
    for old in [*out.glob("acp-epoch-*.safetensors"), *out.glob("acp-optimizer-*.safetensors"), out / "acp_optimizer.safetensors"]:
        if old.name not in (state["weights"], state["optimizer"]):
            old.unlink(missing_ok=True)


def load_acp(path: str | Path) -> AcpNet:
    """An ACP checkpoint (``acp.safetensors`` plus ``acp.json``), in eval mode."""
    stem = _stem(path)
    try:
        meta = json.loads(stem.with_suffix(".json").read_text())
    except (FileNotFoundError, json.JSONDecodeError) as e:
        raise CheckpointError(f"{stem}.json: missing or unreadable ({e})") from e
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{stem}.json: not an ACP checkpoint")
    net = AcpNet(int(meta["width"]))
    tensors = load_tensors(stem.with_suffix(".safetensors"))
    try:
        net.load_state_dict({k: v.float() for k, v in tensors.items()})
    except RuntimeError as e:
        raise CheckpointError(f"{stem}.safetensors: tensors do not match width {meta['width']} ({e})") from e
    return net.eval()
