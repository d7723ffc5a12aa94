"""One training process's place under ``torchrun``: rank, world size, all-reduce, its device."""

from __future__ import annotations

import os

import torch
import torch.distributed as dist


class DistInfo:
    """Rank, world size and whether torch.distributed is in use (read from torchrun's env)."""

    def __init__(self) -> None:
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        self.enabled = self.world > 1

    def init(self, device: torch.device) -> None:
        """Join the process group (nccl on GPU, gloo on CPU) when there are several ranks."""
        if self.enabled and not dist.is_initialized():
            backend = "nccl" if device.type == "cuda" else "gloo"
            dist.init_process_group(backend=backend)

    def sum(self, values: list[float]) -> list[float]:
        """Element-wise sum over ranks (identity in one process)."""
        if not self.enabled:
            return values
        t = torch.tensor(values, dtype=torch.float64)
        dist.all_reduce(t)
        return t.tolist()

    def close(self) -> None:
        """Leave the process group."""
        if self.enabled and dist.is_initialized():
            dist.destroy_process_group()


def select_device(requested: str, d: DistInfo) -> torch.device:
    """The rank's device for ``TrainConfig.device`` (``auto``, ``cpu`` or ``cuda``).

    Raises:
        ValueError: ``cuda`` requested without CUDA.
    """
    if requested == "cuda" or (requested == "auto" and torch.cuda.is_available()):
        if not torch.cuda.is_available():
            raise ValueError("device 'cuda' requested but CUDA is not available")
        torch.cuda.set_device(d.local_rank)
        return torch.device("cuda", d.local_rank)
    return torch.device("cpu")
