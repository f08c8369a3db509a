"""`palace eval`: play a checkpoint without learning and report its mean ± std return."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from palace.commands.values import device_name, whole_number
from palace.errors import PalaceError
from palace.paths import check_target, write_file

HELP = "evaluate a checkpoint (default: the shipped Pong agent): mean ± std return over N episodes, optionally a GIF of one"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", metavar="CHECKPOINT", nargs="?", default=None,
                        help="a checkpoint file written by `palace train` (RUN_DIR/last or "
                             "/best; default: the trained Pong agent that ships with the palace)")
    parser.add_argument("--episodes", metavar="N", default="10",
                        help="episodes to play (default: 10)")
    parser.add_argument("--epsilon", metavar="E", default="0.05",
                        help="chance of a random action, 0..1 (default: 0.05, the Nature "
                        "paper's evaluation ε; with 0 a deterministic pipeline plays the same "
                        "game every time)")
    parser.add_argument("--seed", metavar="S",
                        help="seed of the first episode's reset (default: the run's seed)")
    parser.add_argument("--gif", metavar="FILE",
                        help="write the first episode as an animated GIF (from env.render())")
    parser.add_argument("--device", metavar="DEV", default="cpu",
                        help="torch device to run the network on (default: cpu)")


def _check(args: argparse.Namespace) -> tuple[Path, int, float, int | None, Path | None]:
    """Every argument checked before torch is imported; a PalaceError (one line) otherwise."""
    if args.checkpoint is None:
        from palace.pong import shipped_agent

        checkpoint = shipped_agent()
    else:
        checkpoint = Path(args.checkpoint)
    if not checkpoint.exists():
        raise PalaceError(f"{checkpoint}: no such checkpoint file")
    if checkpoint.is_dir():
        hint = " (did you mean " + str(checkpoint / "last") + "?)" if (
            checkpoint / "last").is_file() else ""
        raise PalaceError(f"{checkpoint}: is a folder, not a checkpoint file{hint}")
    episodes = whole_number("--episodes", args.episodes, minimum=1)
    try:
        epsilon = float(args.epsilon)
    except ValueError:
        raise PalaceError(f"--epsilon: expected a number in 0..1, got {args.epsilon!r}") from None
    if not (math.isfinite(epsilon) and 0.0 <= epsilon <= 1.0):
        raise PalaceError(f"--epsilon: must be in 0..1, got {args.epsilon}")
    seed = None
    if args.seed is not None:
        seed = whole_number("--seed", args.seed, minimum=0)
    device_name("--device", args.device)
    gif = None
    if args.gif is not None:
        gif = check_target(args.gif, "--gif")  # not a folder, link, FIFO… checked before playing
        if gif.suffix.lower() != ".gif":
            raise PalaceError(f"--gif {gif}: the file name must end in .gif")
        folder = gif.parent
        if not folder.is_dir():
            raise PalaceError(f"--gif {gif}: folder {folder} does not exist")
        if not os.access(folder, os.W_OK):
            raise PalaceError(f"--gif {gif}: cannot write in {folder}")
    return checkpoint, episodes, epsilon, seed, gif


def write_gif(frames: list, path: Path, fps: int = 30) -> Path:
    """Frames (H×W×3 uint8 arrays) → an animated GIF that loops, written atomically."""
    from PIL import Image

    images = [Image.fromarray(frame) for frame in frames]
    # An O_EXCL temp name beside the target (never a link planted there), then a rename.
    return write_file(path, lambda fh: images[0].save(
        fh, format="GIF", save_all=True, append_images=images[1:],
        duration=max(1, round(1000 / fps)), loop=0, optimize=False), what="--gif")


def cartpole_frame(env: object, width: int = 300, height: int = 200) -> object:
    """A CartPole picture drawn from the env's state with Pillow.

    Gymnasium draws CartPole with pygame, which is not a dependency of DQN Palace; the cart,
    the pole and the track are simple enough to draw here (same proportions as Gymnasium's).
    """
    import numpy as np
    from PIL import Image, ImageDraw

    base = env.unwrapped  # type: ignore[attr-defined]
    x, _, theta, _ = (float(v) for v in base.state)
    scale = width / (2 * base.x_threshold)
    track_y = height * 0.75
    cart_x = x * scale + width / 2
    image = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    draw.line([(0, track_y), (width, track_y)], fill=(0, 0, 0))
    cart_w, cart_h = 0.104 * width, 0.06 * width
    draw.rectangle([cart_x - cart_w / 2, track_y - cart_h / 2, cart_x + cart_w / 2,
                    track_y + cart_h / 2], fill=(0, 0, 0))
    pole_len, half_w = 2 * base.length * scale, 0.0085 * width
    # θ is measured from the vertical, positive to the right.
    dx, dy = math.sin(theta), -math.cos(theta)
    px, py = -dy * half_w, dx * half_w
    top = (cart_x + dx * pole_len, track_y - cart_h / 4 + dy * pole_len)
    foot = (cart_x, track_y - cart_h / 4)
    draw.polygon([(foot[0] - px, foot[1] - py), (foot[0] + px, foot[1] + py),
                  (top[0] + px, top[1] + py), (top[0] - px, top[1] - py)], fill=(202, 152, 101))
    draw.ellipse([foot[0] - half_w, foot[1] - half_w, foot[0] + half_w, foot[1] + half_w],
                 fill=(129, 132, 203))
    return np.asarray(image)


def _frame_source(config: object, want_frames: bool) -> tuple[str | None, object]:
    """(render_mode for make_env, render function or None) for recording a GIF."""
    if not want_frames:
        return None, None
    if getattr(config, "env_id", "").startswith("CartPole"):
        try:
            import pygame  # noqa: F401
        except ImportError:
            return None, cartpole_frame
    return "rgb_array", None


def run(args: argparse.Namespace) -> int:
    checkpoint, episodes, epsilon, seed, gif = _check(args)
    from dqn.checkpoint import CheckpointError, load_agent
    from dqn.config import ConfigError
    from dqn.envs import make_env
    from dqn.training import check_device, evaluate, prefer_one_cpu_thread

    try:
        check_device(args.device)
        agent = load_agent(checkpoint, device=args.device)
    except (CheckpointError, ConfigError) as exc:
        raise PalaceError(str(exc)) from None
    prefer_one_cpu_thread(agent)
    config = agent.config
    seed = config.seed if seed is None else seed
    render_mode, render = _frame_source(config, gif is not None)
    env = make_env(config, render_mode=render_mode)
    try:
        result = evaluate(agent, env, episodes, epsilon, seed=seed, record=gif is not None,
                          render=render)
    finally:
        env.close()
    returns = ", ".join(f"{r:g}" for r in result.returns)
    print(f"{checkpoint} ({config.preset}, step {agent.step}, episode {agent.episode}): "
          f"mean return {result.mean:.2f} ± {result.std:.2f} over {episodes} episode"
          f"{'s' if episodes != 1 else ''} at ε = {epsilon:g}, seed {seed}")
    wins, losses = sum(r > 0 for r in result.returns), sum(r < 0 for r in result.returns)
    print(f"returns: {returns}")
    print(f"won {wins}, lost {losses}, drawn {episodes - wins - losses} "
          f"(a win: a positive return; in Pong, reaching 21 first)")
    if gif is not None:
        write_gif(result.frames, gif)
        print(f"wrote {gif} ({len(result.frames)} frames)")
    return 0
