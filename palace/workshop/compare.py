"""One comparison of an expected value with the learner's: None when they agree, else one line.

Tensors must agree in type, shape and dtype, then in value (to a tolerance for floats); numbers
to a tolerance; tuples and lists item by item. The line names where they differ, e.g.
`y[3]: expected 0.5, got 1.495 (the done transitions)`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch


@dataclass(frozen=True)
class Raised:
    """A call that raised: only the exception's type is compared."""

    type_name: str
    message: str


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _tensor(expected: torch.Tensor, got: Any, where: str, atol: float, rtol: float) -> str | None:
    if isinstance(got, np.ndarray) and not isinstance(expected, np.ndarray):
        return f"{where}: expected a torch tensor, got a numpy array"
    if not isinstance(got, torch.Tensor):
        return f"{where}: expected a tensor, got {type(got).__name__} {_short(got)}"
    if tuple(got.shape) != tuple(expected.shape):
        return f"{where}: expected shape {list(expected.shape)}, got {list(got.shape)}"
    if got.dtype != expected.dtype:
        return f"{where}: expected dtype {expected.dtype}, got {got.dtype}"
    if expected.numel() == 0:
        return None
    e, g = expected.detach().cpu(), got.detach().cpu()
    if e.dtype.is_floating_point:
        close = torch.isclose(g, e, rtol=rtol, atol=atol, equal_nan=True)
    else:
        close = g == e
    if bool(close.all()):
        return None
    bad = torch.nonzero(~close)[0].tolist()
    index = "".join(f"[{i}]" for i in bad)
    wrong = int((~close).sum())
    return (f"{where}{index}: expected {e[tuple(bad)].item():.6g}, got {g[tuple(bad)].item():.6g}"
            f" ({wrong} of {e.numel()} values differ)")


def _join(where: str, key: str) -> str:
    if not where:
        return key
    return f"{where} {key}" if where.endswith(":") else f"{where}.{key}"


def compare(expected: Any, got: Any, where: str = "result", atol: float = 1e-5,
            rtol: float = 1e-4) -> str | None:
    if isinstance(expected, Raised):
        if isinstance(got, Raised):
            return None if got.type_name == expected.type_name else (
                f"{where}: expected {expected.type_name}, got {got.type_name}: {got.message}")
        return f"{where}: expected {expected.type_name} ({expected.message}), got {_short(got)}"
    if isinstance(got, Raised):
        return f"{where}: raised {got.type_name}: {got.message}"
    if isinstance(expected, torch.Tensor):
        return _tensor(expected, got, where, atol, rtol)
    if isinstance(expected, np.ndarray):
        if not isinstance(got, np.ndarray):
            return f"{where}: expected a numpy array, got {type(got).__name__}"
        return _tensor(torch.from_numpy(expected), torch.from_numpy(got), where, atol, rtol)
    if isinstance(expected, tuple | list):
        if not isinstance(got, tuple | list):
            return f"{where}: expected a {type(expected).__name__} of {len(expected)}, got {type(got).__name__} {_short(got)}"
        if len(got) != len(expected):
            return f"{where}: expected {len(expected)} items, got {len(got)}"
        for index, (e, g) in enumerate(zip(expected, got, strict=True)):
            problem = compare(e, g, f"{where}[{index}]", atol, rtol)
            if problem:
                return problem
        return None
    if isinstance(expected, dict):
        if not isinstance(got, dict) or set(got) != set(expected):
            return f"{where or 'result'}: expected keys {sorted(expected)}, got {_short(got)}"
        for key in expected:
            problem = compare(expected[key], got[key], _join(where, str(key)), atol, rtol)
            if problem:
                return problem
        return None
    if isinstance(expected, bool) or expected is None or isinstance(expected, str):
        return None if got == expected and type(got) is type(expected) else f"{where}: expected {_short(expected)}, got {_short(got)}"
    if isinstance(expected, int | float):
        if isinstance(got, torch.Tensor) and got.numel() == 1:
            return f"{where}: expected a Python number, got a tensor (use float(...) or .item())"
        if isinstance(got, bool) or not isinstance(got, int | float | np.floating | np.integer):
            return f"{where}: expected a number, got {type(got).__name__} {_short(got)}"
        if isinstance(expected, int) and not isinstance(expected, bool) and not float(got).is_integer():
            return f"{where}: expected the whole number {expected}, got {got}"
        if math.isclose(float(got), float(expected), rel_tol=rtol, abs_tol=atol):
            return None
        return f"{where}: expected {expected:.6g}, got {float(got):.6g}"
    return None if got == expected else f"{where}: expected {_short(expected)}, got {_short(got)}"
