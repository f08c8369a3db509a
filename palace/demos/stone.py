"""Stone demos: the Bellman target, one gradient step, MSE vs Huber, the target sync.

Every demo runs the real code: `ReplayBuffer.sample_batch` on real Pong transitions (the seed
preset's pipeline, random play), `AgentDQN._train_q_online`, `AgentDQN._update_q_target` and the
agent's own loss functions. The expensive parts (the emulator, a buffer of real transitions, an
agent with two Nature CNNs) are built once, on first use, behind a lock: the TUI runs demos in
worker threads. torch and gymnasium are imported inside functions so importing this module is
cheap.
"""

from __future__ import annotations

import functools
from typing import Annotated, Any

from palace.demos.base import Choice, Range, demo
from palace.demos.blocks import Block, Series, Table, Text
from palace.demos.lab import DEMO_LOCK, one_torch_thread, overlap_run, seed_config, seed_pong_env

ACTION_NAMES = ("NOOP", "DOWN", "UP")
REAL_TRANSITIONS = 40  # random-play Pong steps kept for the demos (each step is 20 frames)




# ---------------------------------------------------------------- shared, built once


def pong_lab() -> tuple[Any, Any, dict[str, Any]]:
    """The shared lab, built once even when two worker threads ask for it at the same time."""
    with DEMO_LOCK:
        return _build_pong_lab()


@functools.cache
def _build_pong_lab() -> tuple[Any, Any, dict[str, Any]]:
    """(agent, buffer, snapshot): an untrained seed-preset agent (torch seed 0), a ReplayBuffer
    holding REAL_TRANSITIONS real Pong transitions from seeded random play, and a copy of the
    agent's initial weights and optimizer state so every demo call starts from the same twins."""
    import copy

    import torch

    from dqn.agent import AgentDQN
    from dqn.replay import Experience, ReplayBuffer

    config = seed_config()
    with one_torch_thread(), torch.random.fork_rng():
        torch.manual_seed(0)
        agent = AgentDQN(config, (4, 84, 84), 3)
        env = seed_pong_env()  # the one shared emulator: reset with a seed below, never closed
        buffer = ReplayBuffer(REAL_TRANSITIONS, (4, 84, 84), batch_size=8,
                              map_env2model=agent.map_env2model, seed=0)
        state, _ = env.reset(seed=0)
        env.action_space.seed(0)
        while len(buffer) < REAL_TRANSITIONS:
            action = agent.map_env_action(int(env.action_space.sample()))
            next_state, reward, terminated, truncated, _ = env.step(action)
            done = bool(terminated or truncated)
            buffer.store(Experience(state, action, reward, next_state, done))
            state = env.reset()[0] if done else next_state
        snapshot = {"weights": copy.deepcopy(agent.q_online.state_dict()),
                    "optimizer": agent.optimizer,  # a demo may swap in another one
                    "optimizer_state": copy.deepcopy(agent.optimizer.state_dict())}
    return agent, buffer, snapshot


def fresh_agent(learning_rate: float | None = None, loss: str | None = None) -> Any:
    """The shared agent with its initial weights back in both twins and a fresh optimizer.

    Call inside `one_torch_thread()`. Restoring the weights and the agent's own optimizer
    (with its empty state) is far cheaper than building two CNNs again, and every demo call
    then starts from the same point.
    """
    from dqn.agent import build_loss

    agent, _, snapshot = pong_lab()
    agent.q_online.load_state_dict(snapshot["weights"])
    agent.q_target.load_state_dict(snapshot["weights"])
    agent.optimizer = snapshot["optimizer"]
    agent.optimizer.load_state_dict(snapshot["optimizer_state"])  # no running averages yet
    lr = agent.config.learning_rate if learning_rate is None else learning_rate
    for group in agent.optimizer.param_groups:
        group["lr"] = lr
    agent.config = seed_config()
    agent.loss_func = build_loss(loss or agent.config.loss)
    return agent


def sample(buffer: Any, batch_size: int, seed: int) -> tuple[Any, ...]:
    """A batch from the real buffer, drawn with the buffer's own sampler, seeded for the demo."""
    import numpy as np

    buffer.rng = np.random.default_rng(seed)
    return buffer.sample_batch(batch_size)


class FixedBatch:
    """Serves one already-sampled batch to `_train_q_online` again and again.

    The agent's real method samples from whatever it is given; replaying the same batch lets a
    demo compare the loss before and after one step on exactly the same transitions.
    """

    def __init__(self, batch: tuple[Any, ...]) -> None:
        self.batch = batch

    def enough(self) -> bool:
        return True

    def sample_batch(self) -> tuple[Any, ...]:
        return self.batch


def _f(x: float, digits: int = 4) -> str:
    return f"{x:+.{digits}f}"


# ---------------------------------------------------------------- demos


@demo("One Bellman target, term by term")
def bellman_target(batch_size: Annotated[int, Range(1, 16)] = 6,
                   seed: Annotated[int, Range(0, 10_000)] = 0) -> list[Block]:
    """A batch of real Pong transitions and, for each, r + γ · max Q_target(s′, a′) · (1 − done)."""
    import torch

    with one_torch_thread():
        agent = fresh_agent()
        _, buffer, _ = pong_lab()
        states, actions, rewards, next_states, done = sample(buffer, batch_size, seed)
        gamma = agent.config.gamma
        with torch.no_grad():
            q_next = agent.q_target(next_states)
        best = q_next.max(dim=1)
        mask = 1.0 - done.float()
        y = rewards + gamma * best.values * mask

    rows = []
    for i in range(batch_size):
        rows.append([
            i, ACTION_NAMES[int(actions[i])], f"{float(rewards[i]):+.0f}",
            f"{float(best.values[i]):+.4f} {ACTION_NAMES[int(best.indices[i])]}",
            f"{float(mask[i]):.0f}", _f(float(y[i])), _f(float(rewards[i])),
        ])
    table = Table(["row", "a", "r", "max_a′ Q_target(s′, a′)", "1 − done", "y", "y if done"], rows,
                  title=f"{batch_size} of {len(buffer)} real transitions (sampler seed {seed}), γ = {gamma:g}")
    dog = ", ".join(f"{name} {v:+.4f}" for name, v in zip(ACTION_NAMES, q_next[0].tolist(), strict=True))
    scored = int((rewards != 0).sum())
    ended = int(done.sum())
    notes = (f"Row 0: Q_target(s′, ·) = {dog}; Max the dog throws the biggest. "
             f"y = r + {gamma:g} · max_a′ Q_target(s′, a′) · (1 − done) is computed for every row "
             f"at once under no_grad. In this batch {scored} transition(s) carry a point "
             f"(r = ±1) and {ended} end(s) the game. The last column shows what the tea's mask "
             "would do: with done = True the future vanishes and y is just r. The Q-values are "
             "small because the twins are still untrained.")
    return [table, Text(notes)]


@demo("The loss before and after gradient steps")
def loss_step(batch_size: Annotated[int, Range(2, 32)] = 8,
              steps: Annotated[int, Range(1, 10)] = 5,
              optimizer: Annotated[str, Choice("rmsprop", "adam", "sgd")] = "rmsprop",
              learning_rate: Annotated[float, Range(1e-6, 1.0)] = 0.00025,
              loss: Annotated[str, Choice("mse", "huber")] = "mse",
              seed: Annotated[int, Range(0, 10_000)] = 0) -> list[Block]:
    """Real `_train_q_online` steps on one fixed batch: the loss after each, Q-target untouched."""
    import torch
    from torch import optim

    with one_torch_thread():
        agent = fresh_agent(learning_rate, loss)
        if optimizer != "rmsprop":
            factory = {"adam": optim.Adam, "sgd": optim.SGD}[optimizer]
            agent.optimizer = factory(agent.q_online.parameters(), lr=learning_rate)
        _, buffer, _ = pong_lab()
        batch = sample(buffer, batch_size, seed)
        states, actions, rewards, next_states, done = batch
        fixed = FixedBatch(batch)
        probe = slice(0, min(4, batch_size))

        def yhat() -> Any:
            with torch.no_grad():
                return agent.q_online(states[probe]).gather(1, actions[probe].unsqueeze(1)).squeeze(1)

        with torch.no_grad():
            target_before = agent.q_target(states).clone()
            y = rewards + agent.config.gamma * agent.q_target(next_states).max(dim=1).values * (
                1.0 - done.float())
        yhat_before = yhat()
        # each call samples (here: the same batch), computes the loss, then steps: the value it
        # returns is the loss *before* its own step, so steps + 1 calls give steps + 1 readings
        losses = [agent._train_q_online(fixed) for _ in range(steps)]
        with torch.no_grad():
            losses.append(float(agent.loss_func(agent.q_online(states).gather(
                1, actions.unsqueeze(1)).squeeze(1), y)))
            target_drift = float((agent.q_target(states) - target_before).abs().max())
        yhat_after = yhat()

    first = losses[1] - losses[0]
    summary = Table(["", "value"], [
        ["loss before any step", f"{losses[0]:.6f}"],
        ["after 1 step", f"{losses[1]:.6f} ({'down' if first < 0 else 'up'} {abs(first) / losses[0] * 100:.0f} %)"],
        [f"after {steps} step(s)", f"{losses[-1]:.6f}"],
        ["largest change of any Q_target value", f"{target_drift:.1e}"],
    ], title=f"{loss.upper()} on {batch_size} real transitions, {optimizer} lr {learning_rate:g}")
    curve = Series([float(i) for i in range(steps + 1)], {"loss": losses},
                   title="the loss on the same batch after each step", x_label="steps taken",
                   y_label="loss")
    rows = [[i, ACTION_NAMES[int(actions[i])], _f(float(y[i])), _f(float(yhat_before[i])),
             _f(float(yhat_after[i]))] for i in range(probe.stop)]
    detail = Table(["row", "a", "y", "ŷ before", f"ŷ after {steps}"], rows, title="ŷ and its target y")
    note = ("zero_grad, backward, step: the gradient reaches Q-online only (through ŷ); y was "
            "built under no_grad and Q-target is frozen, so its values do not move. Watch RMSprop "
            "at the seed preset's lr: its running average of squared gradients starts at zero, "
            "so the first step moves every weight by about ten times the learning rate and "
            "overshoots, before the steps settle. SGD with lr 0.1 falls smoothly.")
    return [summary, curve, detail, Text(note)]


@demo("MSE vs Huber")
def mse_vs_huber(max_error: Annotated[float, Range(0.5, 20.0)] = 4.0,
                 points: Annotated[int, Range(5, 201)] = 41) -> list[Block]:
    """Both losses (and their gradients) over a range of errors, and on one real batch."""
    import torch

    from dqn.agent import build_loss

    mse, huber = build_loss("mse"), build_loss("huber")
    errors = torch.linspace(-max_error, max_error, points, requires_grad=True)
    zeros = torch.zeros(points)
    values: dict[str, list[float]] = {}
    for name, fn in (("MSE", mse), ("Huber", huber)):
        # reduction is "mean": scale by the count to get each error's own loss and gradient
        per_error = fn(errors, zeros) * points
        (grad,) = torch.autograd.grad(per_error, errors)
        values[name] = [float(fn(e.view(1), z.view(1))) for e, z in zip(errors.detach(), zeros, strict=True)]
        values[f"{name} gradient"] = grad.tolist()
    series = Series([float(e) for e in errors.detach()],
                    {k: values[k] for k in ("MSE", "Huber")},
                    title="loss of one error e = y − ŷ", x_label="e", y_label="loss",
                    marks=[(-1.0, "|e| = 1"), (1.0, "|e| = 1")])
    gradients = Series([float(e) for e in errors.detach()],
                       {k: values[k] for k in ("MSE gradient", "Huber gradient")},
                       title="its gradient: Huber's never exceeds 1 in size", x_label="e",
                       y_label="∂loss/∂e")

    with one_torch_thread():
        agent = fresh_agent()
        _, buffer, _ = pong_lab()
        states, actions, rewards, next_states, done = sample(buffer, 16, 0)
        with torch.no_grad():
            yhat = agent.q_online(states).gather(1, actions.unsqueeze(1)).squeeze(1)
            y = rewards + agent.config.gamma * agent.q_target(next_states).max(dim=1).values * (
                1.0 - done.float())
    gap = (y - yhat).abs()
    batch = Table(["", "MSE", "Huber"], [
        ["loss on 16 real transitions", f"{float(mse(yhat, y)):.5f}", f"{float(huber(yhat, y)):.5f}"],
        ["largest |y − ŷ| in the batch", f"{float(gap.max()):.4f}", f"{float(gap.max()):.4f}"],
        [f"one error of {max_error:g}", f"{max_error ** 2:.3f}",
         f"{(0.5 * max_error ** 2 if max_error <= 1 else max_error - 0.5):.3f}"],
    ], title="the same errors, two losses")
    note = ("For |e| ≤ 1 Huber is ½e², half of MSE's e²; beyond, it grows linearly, so one wild "
            "target pulls with a force of 1, not 2|e|. On the untrained twins every error is "
            "tiny, so both losses agree up to the factor ½.")
    return [series, gradients, batch, Text(note)]


@demo("When the target twin changes")
def target_sync(train_steps: Annotated[int, Range(2, 30)] = 6,
                sync_every: Annotated[int, Range(1, 30)] = 3,
                episode_steps: Annotated[int, Range(10, 5000)] = 156) -> list[Block]:
    """Real gradient steps: the gap between the twins grows, and drops to zero at each sync."""
    import torch

    with one_torch_thread():
        agent = fresh_agent()
        # the same agent code with C = sync_every, counted per gradient step for the demo
        agent.config = seed_config().with_overrides({"target_update_interval": sync_every})
        _, buffer, _ = pong_lab()
        probe = sample(buffer, 4, 1)[0]
        batches = [sample(buffer, 4, 100 + step) for step in range(train_steps)]
        gaps, synced = [0.0], [False]  # step 0: the twins start as copies
        try:
            for step, batch in enumerate(batches, start=1):
                agent._train_q_online(FixedBatch(batch))
                synced.append(agent._update_q_target(step))
                with torch.no_grad():
                    gaps.append(float((agent.q_online(probe) - agent.q_target(probe)).abs().max()))
        finally:
            agent.config = seed_config()

    marks = [(float(s), "sync") for s, hit in zip(range(train_steps + 1), synced, strict=True) if hit]
    series = Series([float(s) for s in range(train_steps + 1)], {"max |Q_online − Q_target|": gaps},
                    title=f"twin gap on 4 probe states, copying every {sync_every} steps",
                    x_label="gradient step", y_label="gap", marks=marks)

    from dqn.config import get_preset

    seed, nature = get_preset("seed"), get_preset("nature")
    rows = []
    for k in range(1, 6):
        episode = k * seed.target_update_interval
        rows.append([k, f"episode {episode}", f"≈ step {episode * episode_steps:,}",
                     f"step {k * nature.target_update_interval:,}"])
    schedule = Table(["sync", f"seed preset (every {seed.target_update_interval} episodes)",
                      f"if episodes last {episode_steps} steps", f"nature preset (every "
                      f"{nature.target_update_interval} steps)"], rows, title="when the copy happens")
    note = ("Between syncs Q-online learns and drifts away from its frozen twin; at a sync "
            "load_state_dict copies every weight and the gap is exactly 0. Counted in episodes, "
            "the seed preset's syncs move in steps whenever episodes get longer or shorter; the "
            "paper (and the nature preset) count steps. With the article's ~156 steps per Pong "
            "episode, 65 episodes ≈ 10,000 steps: the paper's C. (The first RMSprop step is the "
            "biggest: its running average of squared gradients starts at zero.)")
    if sync_every > train_steps:
        note += f" With sync_every {sync_every} > train_steps {train_steps} no copy happens at all."
    return [series, schedule, Text(note)]



# ---------------------------------------------------------------- two workers (overlap)


@demo("Two workers: play with the last cast while the brain is carved")
def overlap_lag(steps: Annotated[int, Range(16, 200)] = 48,
                train_every: Annotated[int, Range(1, 8)] = 4) -> list[Block]:
    """Real overlapped training (CartPole, small MLP): which update the playing weights hold."""
    import torch

    with one_torch_thread():
        watched = overlap_run(steps, train_every, overlap=True, epsilon=0.0)
        random_play = [overlap_run(steps, train_every, overlap, epsilon=1.0)["weights"]
                       for overlap in (False, True)]
    rows = [[step, done, held, done - held] for step, done, held in watched["rows"]]
    table = Table(["training step", "updates done (q_online)", "update held by q_actor", "lag"],
                  rows, title=f"overlap on, an update every {train_every} steps")
    same = torch.equal(random_play[0], random_play[1])
    note = (f"At every training step the acting copy takes the weights of the update that just "
            f"finished, then the next update starts on the second thread: the steps played "
            f"meanwhile use weights exactly one update old (lag 1). With random play (ε = 1) the "
            f"policy is never asked, and the one-thread loop and the overlapped loop end with "
            f"{'identical' if same else 'DIFFERENT'} weights after {steps} steps: same batches, "
            f"same targets, same order.")
    return [table, Text(note)]
