"""Host arrays onto the agent's device without making the host wait; whether bf16 pays.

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


def native_bf16(device: torch.device | str) -> bool:
    """Whether `device` runs bf16 matmuls and convolutions in hardware: a CUDA GPU that
    supports bf16, or a CPU with AMX or AVX512-BF16. Elsewhere bf16 is emulated: on an AVX2
    CPU (an AMD EPYC here) a pixel TD3 update ran 0.11 per second under bf16 autocast against
    0.87 in fp32 (docs/benchmarks/agent_avx2.json); on an AMD EPYC with AVX512-BF16 and no
    AMX, 7.8 against 2.9 (docs/benchmarks/agent_avx512bf16.json)."""
    device = torch.device(device)
    if device.type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device.type == "cpu":
        probes = ("_is_amx_tile_supported", "_is_avx512_bf16_supported")
        return any(getattr(torch.cpu, name, lambda: False)() for name in probes)
    return False


def check_bf16(value: bool | str, key: str = "bf16") -> None:
    """A bf16 setting is true, false or "auto"; anything else fails naming `key`."""
    if not (isinstance(value, bool) or value == "auto"):
        raise ValueError(f"config: {key} must be true, false or auto, got {value!r}")


def use_bf16(value: bool | str, device: torch.device | str, key: str = "bf16") -> bool:
    """A bf16 setting made a bool: true, false, or "auto" (on where native_bf16 says so)."""
    check_bf16(value, key)
    return native_bf16(device) if value == "auto" else value
