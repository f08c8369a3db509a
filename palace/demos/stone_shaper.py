"""Stone Shaper demos: ε decay to its floor, the discount table, seeding, an episode's summary.

They run the real code: `dqn.schedules` (exponential_epsilon, episodes_to_floor),
`dqn.seeding.set_config_seed`, `AgentDQN.select_action`, `ReplayBuffer.sample_batch` and
`AgentDQN.train` on a real CartPole-v1 env (a Pong episode lasts thousands of frames; CartPole's
last a few dozen steps, so whole episodes fit in a demo). torch and gymnasium are imported
inside the functions so importing this module stays cheap.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from palace.demos.base import DemoParamError, Range, demo
from palace.demos.blocks import Block, Series, Table, Text
from palace.demos.lab import cartpole_env, one_torch_thread, seeded_runs

MAX_POINTS = 400  # a Series longer than this is thinned: a terminal plot has ~80 columns




def _thin(n: int) -> list[int]:
    """At most MAX_POINTS indices 0..n-1, always keeping the first and the last."""
    if n <= MAX_POINTS:
        return list(range(n))
    step = (n - 1) / (MAX_POINTS - 1)
    return sorted({round(i * step) for i in range(MAX_POINTS)})


# ---------------------------------------------------------------- demos


@demo("ε decay and the episode it reaches its floor")
def epsilon_decay(epsilon_start: Annotated[float, Range(0.0, 1.0)] = 0.995,
                  epsilon_min: Annotated[float, Range(0.0, 1.0)] = 0.1,
                  decay: Annotated[float, Range(0.5, 0.99999)] = 0.9995,
                  episodes: Annotated[int, Range(10, 50_000)] = 5_000,
                  linear: bool = True) -> list[Block]:
    """ε after each episode with ε ← max(ε_min, ε · decay), and where the albatross sits down."""
    from dqn.schedules import episodes_to_floor, exponential_epsilon, linear_epsilon

    if epsilon_min > epsilon_start:
        raise DemoParamError(f"epsilon_min = {epsilon_min:g} must not exceed epsilon_start = {epsilon_start:g}")

    def curve(d: float) -> list[float]:
        values, eps = [], epsilon_start
        for _ in range(episodes + 1):
            values.append(eps)
            eps = exponential_epsilon(eps, epsilon_min, d)
        return values

    chosen = curve(decay)
    try:
        floor = episodes_to_floor(epsilon_start, epsilon_min, decay)
    except ValueError:
        floor = None  # ε_min = 0: an exponential never gets there
    keep = _thin(episodes + 1)
    lines = {f"decay {decay:g}": [chosen[i] for i in keep]}
    if decay != 0.99:
        article_card = curve(0.99)  # the decay printed on the article's formula card
        lines["decay 0.99 (the article's formula card)"] = [article_card[i] for i in keep]
    if linear and floor:
        # the paper's shape: a straight line that reaches the same floor at the same episode
        lines["linear, same floor episode"] = [linear_epsilon(i, epsilon_start, epsilon_min, floor)
                                               for i in keep]
    marks = [(float(floor), f"floor at episode {floor:,}")] if floor is not None and floor <= episodes else []
    series = Series([float(i) for i in keep], lines, title="ε after each episode",
                    x_label="episode", y_label="ε", marks=marks)

    checkpoints = sorted({0, *range(0, episodes + 1, max(episodes // 10, 1)), episodes})
    table = Table(["episode", "ε"], [[f"{i:,}", f"{chosen[i]:.4f}"] for i in checkpoints],
                  title=f"ε₀ = {epsilon_start:g}, ε_min = {epsilon_min:g}, decay = {decay:g}")
    if floor is None:
        text = (f"With ε_min = 0 the product ε₀ · decayⁿ only approaches 0: the floor is never "
                f"reached. After {episodes:,} episodes ε = {chosen[-1]:.2e}.")
    else:
        exact = math.log(epsilon_min / epsilon_start) / math.log(decay) if epsilon_start > epsilon_min else 0.0
        where = (f"within the {episodes:,} episodes shown" if floor <= episodes
                 else f"after the {episodes:,} episodes shown: this run would never exploit fully")
        text = (f"n = ⌈ln(ε_min/ε₀) / ln(decay)⌉ = ⌈{exact:.3f}⌉ = **{floor:,}** episodes, "
                f"{where}. From then on ε stays at {epsilon_min:g}: the albatross sits on its seat.")
    return [series, table, Text(text)]


@demo("γⁿ: how much a reward n steps ahead is worth")
def discount_table(gamma: Annotated[float, Range(0.0, 1.0)] = 0.99,
                   horizon: Annotated[int, Range(1, 2_000)] = 100) -> list[Block]:
    """The discount table of the seed preset's hyperparameters, for any γ."""
    from dqn.config import get_preset

    seed_gamma = get_preset("seed").gamma
    steps = sorted({n for n in (1, 10, 50, 100, 200, 500, 1000) if n <= horizon} | {horizon})
    rows = [[n, f"{gamma ** n:.4f}", f"{gamma ** n * 100:.1f} %", f"{seed_gamma ** n * 100:.1f} %"]
            for n in steps]
    table = Table(["n", "γⁿ", "weight", f"seed preset (γ = {seed_gamma:g})"], rows,
                  title=f"a reward n steps ahead, discounted with γ = {gamma:g}")
    keep = _thin(horizon + 1)
    half = next((n for n in range(horizon + 1) if gamma ** n <= 0.5), None)
    marks = [(float(half), f"half its value at n = {half}")] if half is not None else []
    series = Series([float(n) for n in keep], {"γⁿ": [gamma ** n for n in keep]},
                    title="weight of a future reward", x_label="steps ahead n", y_label="γⁿ",
                    marks=marks)
    if gamma < 1:
        horizon_text = (f"The weights add up to 1/(1 − γ) = {1 / (1 - gamma):,.1f}: γ = {gamma:g} "
                        f"looks roughly that many steps ahead.")
    else:
        horizon_text = "With γ = 1 nothing is discounted and the sum of future rewards can grow without bound."
    return [table, series, Text(horizon_text)]


@demo("Same seed, same run")
def seeding(seed: Annotated[int, Range(0, 1_000_000)] = 42,
            other_seed: Annotated[int, Range(0, 1_000_000)] = 43,
            actions: Annotated[int, Range(5, 60)] = 20,
            epsilon: Annotated[float, Range(0.0, 1.0)] = 0.5) -> list[Block]:
    """Three short runs (seed, seed again, another seed): ε-greedy actions, batch slots, a weight."""
    first, again, other = seeded_runs(seed, other_seed, actions, epsilon)

    def show(values: list, sep: str = " ") -> str:
        return sep.join(f"{v:.5f}" if isinstance(v, float) else str(v) for v in values)

    rows = [[label, show(run["actions"], ""), show(run["slots"]), show(run["weight"])]
            for label, run in ((f"seed {seed}", first), (f"seed {seed} again", again),
                               (f"seed {other_seed}", other))]
    table = Table(["run", "actions", "batch slots", "1st weight"], rows,
                  title=f"set_config_seed, then {actions} ε-greedy actions (ε = {epsilon:g}) of a "
                        "cartpole-preset agent, one batch of 8 from a replay buffer, q_online's first weight")
    same = first == again
    differs = sum(a != b for a, b in zip(first["actions"], other["actions"], strict=True))
    verdict = (f"Same seed: the two runs are **{'identical' if same else 'DIFFERENT'}**. "
               f"Seed {other_seed}: {differs} of {actions} actions differ"
               + (", the batch slots differ" if first["slots"] != other["slots"] else "")
               + (" and so do the initial weights." if first["weight"] != other["weight"] else "."))
    if seed == other_seed:
        verdict += " (You chose the same number twice, so all three runs agree.)"
    return [table, Text(verdict)]


def summarise_episodes(episodes: int, seed: int) -> tuple[list[Any], list[Any]]:
    """Train a cartpole-preset agent for `episodes` real episodes; (episode events, step events)."""
    import torch

    from dqn.agent import AgentDQN
    from dqn.config import get_preset
    from dqn.events import EpisodeEvent
    from dqn.replay import ReplayBuffer

    # The cartpole preset, with ε decayed per episode like the seed preset so each line of the
    # monument shows one decay, and learning from the first full batch on.
    config = get_preset("cartpole").with_overrides({
        "seed": seed, "device": "cpu", "batch_size": 16, "buffer_size": 2_000,
        "learning_starts": 16, "epsilon_schedule": "exponential", "epsilon_start": 1.0,
        "epsilon_min": 0.05, "epsilon_decay": 0.9,
    })
    with one_torch_thread(), torch.random.fork_rng():
        torch.manual_seed(seed)
        agent = AgentDQN(config, (4,), 2)
        buffer = ReplayBuffer(config.buffer_size, (4,), config.batch_size,
                              state_dtype=torch.float32, seed=seed)
        env = cartpole_env()
        episode_events, step_events = [], []
        for event in agent.train(env, buffer, episodes=episodes):
            (episode_events if isinstance(event, EpisodeEvent) else step_events).append(event)
    return episode_events, step_events


@demo("The sculptor's record of real episodes")
def episode_summary(episodes: Annotated[int, Range(1, 12)] = 6,
                    seed: Annotated[int, Range(0, 10_000)] = 0,
                    window: Annotated[int, Range(1, 5)] = 3) -> list[Block]:
    """Real CartPole episodes of training: each one's reward sum, mean loss and ε after decay."""
    ends, steps = summarise_episodes(episodes, seed)
    rows = []
    for end in ends:
        own = [s for s in steps if s.episode == end.episode]
        losses = [s.loss for s in own if s.loss is not None]
        rows.append([end.episode, end.length, f"{sum(s.reward for s in own):.0f}",
                     f"{end.total_reward:.0f}", len(losses),
                     "—" if end.mean_loss is None else f"{end.mean_loss:.4f}", f"{end.epsilon:.3f}"])
    table = Table(["episode", "steps", "Σ rewards", "total_reward", "trained",
                   "mean_loss", "ε after"], rows,
                  title="what the sculptor chisels (EpisodeEvent), next to the steps it sums")
    rewards = [e.total_reward for e in ends]
    smooth = [sum(rewards[max(0, i - window + 1): i + 1]) / len(rewards[max(0, i - window + 1): i + 1])
              for i in range(len(rewards))]
    x = [float(e.episode) for e in ends]
    reward_series = Series(x, {"total reward": rewards, f"moving average ({window})": smooth},
                           title="reward per episode", x_label="episode", y_label="reward")
    loss_points = [e.mean_loss if e.mean_loss is not None else 0.0 for e in ends]
    loss_series = Series(x, {"mean loss": loss_points}, title="mean loss per episode",
                         x_label="episode", y_label="loss")
    note = ("CartPole pays +1 per step the pole stays up, so an episode's reward sum equals its "
            "length. The first episode's early steps have no loss (the buffer cannot yet give a "
            "batch of 16): they are left out of its mean, not counted as 0. ε shrinks once per "
            "episode (decay 0.9 here, so the change is visible in a few episodes).")
    return [table, reward_series, loss_series, Text(note)]


@demo("The shipped agent's own training run")
def shipped_run(window: Annotated[int, Range(1, 100)] = 20) -> list[Block]:
    """The run that trained the Pong agent shipped with the palace, drawn from its own files."""
    from palace import shipped
    from palace.runlog import moving_average, read_eval, read_metrics

    if shipped.shipped_summary() is None:
        raise DemoParamError(f"no shipped run in this install ({shipped.RUN_DIR} is missing)")
    metrics = read_metrics(shipped.RUN_DIR / "metrics.csv")
    evals = read_eval(shipped.RUN_DIR / "eval.csv")
    summary = shipped.summarise(shipped.RUN_DIR, window)
    steps = [float(s) for s in metrics["step"]]
    smooth = moving_average(metrics["total_reward"], window)
    pad = [math.nan] * (len(steps) - len(smooth))  # the first episodes have no full window
    keep = _thin(len(steps))
    reward = Series([steps[i] for i in keep],
                    {"return per game": [float(metrics["total_reward"][i]) for i in keep],
                     f"moving average ({window} games)": [(pad + list(smooth))[i] for i in keep]},
                    title="training return (ε-greedy, one line per game)", x_label="agent step",
                    y_label="score difference")
    eval_x = [float(s) for s in evals["step"]]
    evaluation = Series(eval_x, {"evaluation mean": [float(v) for v in evals["mean_return"]],
                                 f"Nature DQN {shipped.NATURE_SCORE}": [shipped.NATURE_SCORE] * len(eval_x),
                                 f"human {shipped.HUMAN_SCORE}": [shipped.HUMAN_SCORE] * len(eval_x)},
                        title=f"evaluation: {summary.eval_games} games at ε = {summary.eval_epsilon:g}",
                        x_label="agent step", y_label="mean score difference")
    losses = metrics["mean_loss"]
    loss = Series([steps[i] for i in keep], {"mean Huber loss": [float(losses[i]) for i in keep]},
                  title="mean loss per game", x_label="agent step", y_label="loss")
    epsilon = Series([steps[i] for i in keep], {"ε": [float(metrics["epsilon"][i]) for i in keep]},
                     title="ε at the end of each game", x_label="agent step", y_label="ε")
    rows = [[f"{int(s):,}", f"{m:+.1f} ± {d:.1f}", f"{int(w)}/{int(w + lo)}"]
            for s, m, d, w, lo in zip(evals["step"], evals["mean_return"], evals["std_return"],
                                      evals["wins"], evals["losses"], strict=True)]
    table = Table(["step", "evaluation mean", "games won"], rows,
                  title="every evaluation of the run (eval.csv)")
    def passes(level: str, step: int | None) -> str:
        return f"never passes {level}" if step is None else f"passes {level} at step {step:,}"

    note = (f"{summary.steps:,} agent steps in {summary.hours:.1f} h on a 2-core CPU. The "
            f"{window}-game moving average of the training return "
            f"{passes('0', summary.steps_to_zero)} and {passes('+18', summary.steps_to_18)}. "
            f"Best evaluation: {summary.eval_mean:+.1f} ± {summary.eval_std:.1f} at "
            f"step {summary.eval_step:,} (the Nature paper's DQN: {shipped.NATURE_SCORE}; a random "
            f"policy: {shipped.RANDOM_SCORE}). Watch it play: w on this card, or `palace watch`.")
    return [evaluation, reward, table, loss, epsilon, Text(note)]
