"""A torch ``Dataset`` over the on-disk format. Imports torch, so ``airl`` does not import
this module on its own."""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset

from airl.data.format import DatasetReader


class ExpertDataset(Dataset):
    """(image, wheel_speeds) -> expert [throttle, steering] pairs, memory-mapped.

    Items are ``(image uint8 tensor (3, H, W), wheel_speeds float32 (k,) (4 for AutoRally), label float32 (2,))``;
    normalisation belongs to the model.
    """

    def __init__(self, root: str):
        self.reader = DatasetReader(root)

    def __len__(self) -> int:
        return len(self.reader)

    def __getitem__(self, i: int):
        f = self.reader[i]
        image = torch.from_numpy(np.ascontiguousarray(f["image"].transpose(2, 0, 1)))
        return image, torch.from_numpy(f["wheel_speeds"].copy()), torch.from_numpy(f["expert"].copy())
