"""One seed for every random number generator a training run touches."""

from __future__ import annotations

import os
import random

import numpy as np
import torch


def set_config_seed(seed: int) -> None:
    """Seed Python, NumPy and PyTorch (CPU and CUDA), and make cuDNN deterministic.

    The environment is seeded separately, at its first reset (`env.reset(seed=seed)`), which
    `AgentDQN` does for you; the replay buffer's sampler is seeded from `seed` too.
    """
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    if torch.cuda.is_available():
        torch.cuda.manual_seed_all(seed)
    # Autotuned kernels may differ from run to run; pin them so a seed reproduces a run.
    torch.backends.cudnn.benchmark = False
    torch.backends.cudnn.deterministic = True
    # Only affects subprocesses started after this point (the current interpreter's hash
    # seed is fixed at start-up), kept because the article sets it and workers inherit it.
    os.environ["PYTHONHASHSEED"] = str(seed)
