"""Host arrays onto the agent's device without making the host wait.

On CUDA, a batch is copied into page-locked (pinned) memory and sent with
`non_blocking=True`, so the copy overlaps the GPU's work; on the CPU the tensor
simply views the NumPy array (no copy). Update metrics stay 0-d device tensors
on a GPU (`metrics_out`): reading one is a host sync, so the training loop reads
them only when it logs.
"""

from __future__ import annotations

import numpy as np
import torch


def to_device(array: np.ndarray, device: torch.device, dtype: torch.dtype | None = None) -> torch.Tensor:
    tensor = torch.from_numpy(np.ascontiguousarray(array))
    if device.type == "cuda":
        tensor = tensor.pin_memory().to(device, non_blocking=True)
    return tensor if dtype is None else tensor.to(dtype)


def metrics_out(metrics: dict[str, torch.Tensor], device: torch.device) -> dict[str, float | torch.Tensor]:
    """Floats on the CPU (one stack, one read); on a GPU the tensors themselves (no sync)."""
    if device.type == "cuda":
        return {k: v.detach() for k, v in metrics.items()}
    return dict(zip(metrics, torch.stack(list(metrics.values())).tolist(), strict=True))
