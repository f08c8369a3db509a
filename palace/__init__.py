"""DQN Palace: a terminal memory palace for Deep Q-Networks, over the real `dqn` package."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dqn-palace")
except PackageNotFoundError:  # running from a checkout that was never installed
    __version__ = "0.0.0+checkout"
