"""Drawing Compass demos: the real Nature CNN (`dqn.network.Network`) and the agent's twin networks.

The batches are real Pong states: a small pool of transitions played once through the article's
wrapper (`dqn.preprocessing.PreprocessingWrapper`) and kept for every later run. Networks are
built fresh inside `torch.random.fork_rng`, so a demo's `seed` reproduces its numbers without
touching the app's global random state. torch is imported inside the functions only.
"""

from __future__ import annotations

from typing import Annotated, Any

from palace.demos.base import Choice, Range, demo
from palace.demos.blocks import Block, Table, Text
from palace.demos.lab import (
    old_network,
    one_torch_thread,
    pool_agent,
    seeded_network,
    state_batch,
    weight_gap,
)

ACTION_NAMES = ("NOOP", "DOWN", "UP")

def _shape(t: Any) -> str:
    return "[" + ", ".join(str(d) for d in t.shape) + "]"


def _layer_rows(model: Any, x: Any) -> tuple[list[list[Any]], int, int]:
    """One row per layer (name, kind, output shape, parameters, multiply-adds) from a real forward."""
    import torch
    from torch import nn

    rows: list[list[Any]] = []
    totals = {"params": 0, "macs": 0}

    def record(name: str) -> Any:
        def hook(module: nn.Module, inputs: tuple[Any, ...], output: Any) -> None:
            params = sum(p.numel() for p in module.parameters(recurse=False))
            if isinstance(module, nn.Conv2d):
                kh, kw = module.kernel_size
                macs = output[0].numel() * module.in_channels * kh * kw
                kind = f"Conv2d {module.out_channels}·{kh}×{kw}/{module.stride[0]}"
            elif isinstance(module, nn.Linear):
                macs = module.in_features * module.out_features
                kind = f"Linear {module.in_features:,} → {module.out_features:,}"
            else:
                macs = 0
                kind = type(module).__name__
            totals["params"] += params
            totals["macs"] += macs
            rows.append([name, kind, _shape(output), f"{params:,}", f"{macs:,}" if macs else "—"])
        return hook

    handles = [m.register_forward_hook(record(n)) for n, m in model.named_children()]
    try:
        with torch.no_grad():
            model(x)
    finally:
        for h in handles:
            h.remove()
    return rows, totals["params"], totals["macs"]


def static_layer_rows(model: Any, batch: int) -> tuple[list[list[Any]], int, int]:
    """The rows of `_layer_rows` worked out from each layer's sizes, without running it.

    For the "meta" model: torch's first forward on the meta device costs ~6 s of one-off set-up,
    and its output is only the shape, which (in − kernel) / stride + 1 gives directly. The test
    suite checks that this agrees with the real forward on the Nature network.
    """
    from torch import nn

    shape = [batch, 4, 84, 84]
    rows: list[list[Any]] = []
    total_params = total_macs = 0
    for name, module in model.named_children():
        params = sum(p.numel() for p in module.parameters(recurse=False))
        macs = 0
        kind = type(module).__name__
        if isinstance(module, nn.Conv2d):
            (kh, kw), (sh, sw) = module.kernel_size, module.stride
            shape = [batch, module.out_channels, (shape[2] - kh) // sh + 1, (shape[3] - kw) // sw + 1]
            macs = shape[1] * shape[2] * shape[3] * module.in_channels * kh * kw
            kind = f"Conv2d {module.out_channels}·{kh}×{kw}/{sh}"
        elif isinstance(module, nn.Flatten):
            flat = 1
            for d in shape[1:]:
                flat *= d
            shape = [batch, flat]
        elif isinstance(module, nn.Linear):
            shape = [batch, module.out_features]
            macs = module.in_features * module.out_features
            kind = f"Linear {module.in_features:,} → {module.out_features:,}"
        total_params += params
        total_macs += macs
        rows.append([name, kind, "[" + ", ".join(map(str, shape)) + "]", f"{params:,}", f"{macs:,}" if macs else "—"])
    return rows, total_params, total_macs


@demo("The network layer by layer: shapes, parameters, work")
def layer_shapes(
    batch: Annotated[int, Range(1, 32)] = 1,
    architecture: Annotated[str, Choice("nature", "article-old")] = "nature",
) -> list[Block]:
    """Pushes a batch of real Pong states through the real Network and records every layer.

    "article-old" is the slow first design of the article; it is built on torch's `meta` device
    (no memory) and sized layer by layer, because its first dense layer alone has 85 million weights.
    """

    with one_torch_thread():
        if architecture == "nature":
            model = seeded_network(0)
            x = state_batch(batch, 0)
            rows, params, macs = _layer_rows(model, x)
        else:
            rows, params, macs = static_layer_rows(old_network("meta"), batch)
    return [
        Table(["layer", "kind", "output shape", "parameters", "multiply-adds per state"], rows,
              title=f"{architecture}: input [{batch}, 4, 84, 84]"),
        Text(f"**{params:,} parameters** in total, **{macs / 1e6:,.1f} million multiply-adds** per state. "
             + ("The convolutions shrink 84 → 20 → 9 → 7, so the flatten hands 64·7·7 = 3,136 numbers to the "
                "dense layer of 512, and the last layer has one raw output per action (no activation)."
                if architecture == "nature" else
                "With stride 1 the feature maps stay large (78 → 74 → 72), so the flatten hands 32·72·72 = "
                "165,888 numbers to the dense layer: far more work per state than the Nature network, "
                "which is why this design converged so slowly.")),
    ]


@demo("max and argmax with and without dim, on real Q-values")
def max_argmax_dims(
    batch: Annotated[int, Range(2, 16)] = 6,
    seed: Annotated[int, Range(0, 10_000)] = 0,
) -> list[Block]:
    """Q-values of an untrained Network for `batch` real Pong states, reduced three ways."""
    with one_torch_thread():
        q = seeded_network(seed)(state_batch(batch, seed)).detach()
    rows = [[f"state {i}", *[f"{v:+.4f}" for v in q[i].tolist()]] for i in range(batch)]
    flat = int(q.argmax())
    per_state = q.max(dim=1)
    per_action = q.max(dim=0)
    return [
        Table(["", *ACTION_NAMES], rows, title=f"q = Network(states): shape {_shape(q)} = [batch, actions]"),
        Table(["call", "result", "shape"], [
            ["q.max()", f"{float(q.max()):+.4f}", _shape(q.max())],
            ["q.argmax()", f"{flat} (flat index: state {flat // q.shape[1]}, action {flat % q.shape[1]})",
             _shape(q.argmax())],
            ["q.max(dim=0).values", ", ".join(f"{v:+.4f}" for v in per_action.values.tolist()),
             _shape(per_action.values)],
            ["q.argmax(dim=0)", ", ".join(str(i) for i in per_action.indices.tolist()) + "  (best state per action)",
             _shape(per_action.indices)],
            ["q.max(dim=1).values", ", ".join(f"{v:+.4f}" for v in per_state.values.tolist()),
             _shape(per_state.values)],
            ["q.argmax(dim=1)", ", ".join(ACTION_NAMES[i] for i in per_state.indices.tolist()),
             _shape(per_state.indices)],
        ], title="Three reductions"),
        Text("Without `dim` you get one number for the whole table. `dim=0` collapses the rows: for each "
             "action, the best state. `dim=1` collapses the columns: for each state, its best action "
             "(argmax, what the agent plays) and that action's value (max, what the Bellman target uses). "
             "DQN always wants one answer per state, so it reduces with `dim=1`."),
    ]


@demo("gather picks each state's Q-value of the action taken")
def gather_actions(
    batch: Annotated[int, Range(2, 16)] = 6,
    seed: Annotated[int, Range(0, 10_000)] = 0,
) -> list[Block]:
    """`q.gather(1, actions.unsqueeze(1))` next to plain indexing `q[arange(B), actions]`."""
    import torch

    with one_torch_thread():
        q = seeded_network(seed)(state_batch(batch, seed)).detach()
        actions = torch.randint(0, q.shape[1], (batch,), generator=torch.Generator().manual_seed(seed))
        index = actions.unsqueeze(1)
        gathered = q.gather(dim=1, index=index)
        indexed = q[torch.arange(batch), actions]
    rows = [[f"state {i}", "  ".join(f"{v:+.4f}" for v in q[i].tolist()), f"{int(a)} {ACTION_NAMES[int(a)]}",
             f"{float(g):+.4f}", f"{float(x):+.4f}"]
            for i, (a, g, x) in enumerate(zip(actions, gathered[:, 0], indexed, strict=True))]
    same = bool(torch.equal(gathered.squeeze(1), indexed))
    return [
        Table(["", "Q-values (NOOP DOWN UP)", "action taken", "gather", "indexing"], rows,
              title="Q(s, a) for the action actually taken"),
        Table(["tensor", "shape"], [
            ["q", _shape(q)], ["actions", _shape(actions)], ["actions.unsqueeze(1)", _shape(index)],
            ["q.gather(dim=1, index=actions.unsqueeze(1))", _shape(gathered)],
            ["… .squeeze(1)", _shape(gathered.squeeze(1))], ["q[torch.arange(B), actions]", _shape(indexed)],
        ], title="Shapes"),
        Text(f"gather and indexing agree: **{same}**. gather needs an index with as many dimensions as q, "
             "hence `unsqueeze(1)`: [B] → [B, 1]; in each row it picks the column the index names."),
    ]


@demo("ReLU at work, and why the output stays raw")
def relu_and_raw_q(
    batch: Annotated[int, Range(1, 16)] = 6,
    seed: Annotated[int, Range(0, 10_000)] = 0,
) -> list[Block]:
    """How many values each ReLU zeroes on real Pong states, then raw Q-values next to a softmax."""
    import torch
    from torch import nn

    with one_torch_thread():
        net = seeded_network(seed)
        seen: list[list[Any]] = []

        def hook(name: str) -> Any:
            def record(module: nn.Module, inputs: tuple[Any, ...], output: Any) -> None:
                before = inputs[0]
                seen.append([name, f"{int((before < 0).sum()):,} of {before.numel():,}",
                             f"{float((output == 0).float().mean()):.0%}", f"{float(before.min()):+.3f}",
                             f"{float(output.min()):+.3f}"])
            return record

        handles = [m.register_forward_hook(hook(n)) for n, m in net.named_children() if isinstance(m, nn.ReLU)]
        try:
            with torch.no_grad():
                q = net(state_batch(batch, seed))
        finally:
            for h in handles:
                h.remove()
        probabilities = torch.softmax(q, dim=1)
    rows = [[f"state {i}", "  ".join(f"{v:+.4f}" for v in q[i].tolist()),
             "  ".join(f"{v:.3f}" for v in probabilities[i].tolist())] for i in range(batch)]
    negative = int((q < 0).sum())
    return [
        Table(["ReLU", "negative inputs", "outputs that are 0", "lowest input", "lowest output"], seen,
              title=f"Four ReLUs on {batch} real Pong state{'s' if batch > 1 else ''}"),
        Table(["", "raw Q-values (NOOP DOWN UP)", "softmax of them (what NOT to output)"], rows,
              title="The output layer has no activation"),
        Text(f"Every negative input of a ReLU leaves as 0 and its lowest output is 0. The last layer is left "
             f"raw: {negative} of the {q.numel()} Q-values here are negative, as returns may be. A softmax "
             "would force every row to sum to 1, a scale that no Bellman target y = r + γ·max Q(s′, a′) obeys."),
    ]


@demo("Twin networks: equal after load_state_dict, apart after one step")
def twin_networks(
    learning_rate: Annotated[float, Range(1e-6, 1e-2)] = 0.00025,
    batch: Annotated[int, Range(2, 32)] = 16,
    seed: Annotated[int, Range(0, 10_000)] = 0,
) -> list[Block]:
    """A real AgentDQN (seed preset), one `_train_q_online` step on real transitions, then a sync."""
    import torch

    with one_torch_thread():
        agent, buffer = pool_agent(learning_rate, batch, seed)
        probe = state_batch(1, seed)

        def q_of(net: Any) -> str:
            with torch.no_grad():
                return "  ".join(f"{v:+.5f}" for v in net(probe)[0].tolist())

        def stage(moment: str) -> list[str]:
            return [moment, f"{weight_gap(agent):.2e}", q_of(agent.q_online), q_of(agent.q_target)]

        stages = [stage("after load_state_dict (construction)")]
        loss = agent._train_q_online(buffer)
        stages.append(stage(f"after one step (loss {loss:.5f})"))
        interval = agent.config.target_update_interval
        agent._update_q_target(interval)
        stages.append(stage("after _update_q_target"))
    trainable = sum(p.requires_grad for p in agent.q_target.parameters())
    return [
        Table(["moment", "largest weight gap", "q_online(s)", "q_target(s)"], stages,
              title="The twins through one training step and one sync"),
        Table(["", "q_online", "q_target"], [
            ["mode", "train" if agent.q_online.training else "eval", "train" if agent.q_target.training else "eval"],
            ["tensors with requires_grad", sum(p.requires_grad for p in agent.q_online.parameters()), trainable],
            ["optimizer", type(agent.optimizer).__name__, "none: never trained directly"],
        ], title="Who learns"),
        Text("Both twins start as exact copies. One RMSprop step moves only q_online, so the targets y "
             "computed from q_target stay put while q_online chases them; the sync copies the brain "
             f"across every {interval} episodes in the seed preset. RMSprop divides each "
             "gradient by the root of its running mean square, so on the very first step every weight "
             f"moves by about 10 × the learning rate ({10 * learning_rate:.1e}), whatever its gradient's size."),
    ]
