"""Checkpoints: written atomically, read with torch.load(weights_only=True), checked against the config."""

import dataclasses
from pathlib import Path

import torch

from heural.files import atomic_write
from heural.errors import ConfigError
from heural.policies.base import TrainedOn

# The keys of a checkpoint's trained_on dict: TrainedOn's fields.
TRAINED_ON = tuple(f.name for f in dataclasses.fields(TrainedOn))


def save(path: Path, state: dict) -> None:
    """Write `state` atomically (heural.files): never a half checkpoint."""
    atomic_write(path, lambda tmp: torch.save(state, tmp))


def load(path: Path, net: torch.nn.Module) -> dict:
    """Read a checkpoint and load its policy weights into `net`; returns its state, with
    `trained_on` (stored as a dict) read as TrainedOn.

    A file that is not a checkpoint, or whose network does not fit the config (robot
    features, widths), is a ConfigError with one line.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"checkpoint {path}: file not found")
    try:
        state = torch.load(path, weights_only=True, map_location="cpu")
    except Exception as err:
        raise ConfigError(f"checkpoint {path}: not a readable checkpoint ({type(err).__name__})") from None
    if not isinstance(state, dict) or "policy" not in state:
        raise ConfigError(f"checkpoint {path}: holds no policy weights")
    if "trained_on" not in state:
        raise ConfigError(f"checkpoint {path}: says nothing of the fleet and tasks it was trained on (an older format)")
    expected = {k: tuple(v.shape) for k, v in net.state_dict().items()}
    found = {k: tuple(v.shape) for k, v in state["policy"].items()}
    if expected != found:
        diff = sorted(set(expected.items()) ^ set(found.items()))[0][0]
        raise ConfigError(f"checkpoint {path}: its network does not fit the config (first difference at {diff}: "
                          f"config {expected.get(diff)}, checkpoint {found.get(diff)}); check charging and policy.hidden/head")
    trained_on = state["trained_on"]
    if not isinstance(trained_on, dict) or sorted(trained_on) != sorted(TRAINED_ON):
        found = sorted(trained_on) if isinstance(trained_on, dict) else type(trained_on).__name__
        raise ConfigError(f"checkpoint {path}: its trained_on holds {found}, not {list(TRAINED_ON)}")
    net.load_state_dict(state["policy"])
    return {**state, "trained_on": TrainedOn(**trained_on)}
