"""DQN Palace: a terminal memory palace for Deep Q-Networks, over the real `dqn` package."""

# The one place the version is written: pyproject.toml reads it from here (a static string, so
# `palace` does not pay for importlib.metadata at every start).
__version__ = "0.1.0"
