"""The article's Deep Q-Network, as plain PyTorch + Gymnasium modules.

Nothing in this package imports `palace`, Textual or any UI code: it can be used on its own.
Importing `dqn` itself is cheap (no torch): import the submodules you need, e.g.
`from dqn.agent import AgentDQN`, `from dqn.config import get_preset`.

Modules: actions (6 → 3 actions), preprocessing (PreprocessingWrapper), envs (make_env),
network (Network, MLPNetwork), replay (Experience, ReplayBuffer, BinaryReplayBuffer),
schedules (ε), agent (AgentDQN), events (StepEvent, EpisodeEvent), config (Config, presets),
seeding (set_config_seed).
"""
