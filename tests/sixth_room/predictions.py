"""The sixth room's `predict` functions (no arguments; they return the value to predict)."""

from __future__ import annotations


def mirrored_discount() -> float:
    """γ² for γ = 0.9, computed, not typed in."""
    gamma = 0.9
    return round(gamma * gamma, 2)
