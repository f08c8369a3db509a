"""Values behind the Drawing Table's `predict` prompts, computed on the real emulator and wrapper."""

from __future__ import annotations

from palace.demos.lab import one_torch_thread, pong_env, wrapper


def raw_frame_shape() -> tuple[int, ...]:
    """Shape of one raw PongNoFrameskip-v4 observation: (210, 160, 3)."""
    with one_torch_thread():
        frame, _ = pong_env().reset()
    return tuple(int(d) for d in frame.shape)


def model_to_env_actions() -> tuple[int, ...]:
    """The env actions that model indices 0, 1, 2 stand for: (0, 3, 2)."""
    from dqn.actions import map_model_action

    return tuple(map_model_action(index) for index in range(3))


def frames_per_agent_step() -> int:
    """Emulator frames that one PreprocessingWrapper.step advances (skip 4, stack 4): 20."""
    with one_torch_thread():
        prep = wrapper()
        _, info = prep.reset()
        before = info.get("episode_frame_number", 0)
        _, _, _, _, info = prep.step(0)
    return int(info["episode_frame_number"] - before)


def grayscale_shape() -> tuple[int, ...]:
    """Shape of `_grayscale_frame` on a raw frame: (1, 210, 160)."""
    with one_torch_thread():
        frame, _ = pong_env().reset()
        gray = wrapper()._grayscale_frame(frame)
    return tuple(gray.shape)


def resized_pixel_count() -> int:
    """Pixels left after `_resize_frame`: 84 × 84 = 7056."""
    with one_torch_thread():
        frame, _ = pong_env().reset()
        prep = wrapper()
        small = prep._resize_frame(prep._grayscale_frame(frame))
    return int(small.numel())


def reset_state_shape() -> tuple[int, ...]:
    """Shape of the state that PreprocessingWrapper.reset returns: (4, 84, 84)."""
    with one_torch_thread():
        state, _ = wrapper().reset()
    return tuple(state.shape)


def normalised_pixel_as_uint8() -> int:
    """A pixel of 200, divided by 255 and stored as uint8 (the article's bug): 0."""
    import torch

    return int((torch.tensor([200], dtype=torch.uint8).float() / 255.0).to(torch.uint8).item())


def max_episode_frames() -> int:
    """Emulator frames after which PongNoFrameskip-v4 truncates an episode: 108,000."""
    with one_torch_thread():
        return int(pong_env().unwrapped.ale.getInt("max_num_frames_per_episode"))
