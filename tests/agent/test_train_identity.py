"""A short seeded PPO training gives, to the bit, the train.csv and weights the trainer gave before it was
made faster: the speed-ups (minibatches gathered once per epoch, the figures converted once per update,
the parameters listed once) do the same work, in the same order.

The pinned digests are sha256s of train.csv without its timing columns (steps_per_s, wall_s), rows
joined by newlines, and of best.pt's and last.pt's weights, the state_dict's tensors in key order.
"""

import csv
import hashlib

import pytest
import torch

from heural.build import build
from heural.job import trained_agent

SHORT = ("policy=ppo", "tasks=30", "fleet=4", "trainer.episodes=10", "trainer.num_steps=64", "trainer.num_envs=2",
         "trainer.validate_every=3", "trainer.validation_lists=1")
TIMING = ("steps_per_s", "wall_s")


def digests(folder) -> dict[str, str]:
    with (folder / "train.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    text = "\n".join(",".join(v for k, v in row.items() if k not in TIMING) for row in rows)
    out = {"train.csv": hashlib.sha256(text.encode()).hexdigest()}
    for name in ("best.pt", "last.pt"):
        state = torch.load(folder / "checkpoints" / name, weights_only=True)["policy"]
        out[name] = hashlib.sha256(b"".join(state[k].numpy().tobytes() for k in sorted(state))).hexdigest()
    return out, rows


@pytest.mark.parametrize("extra, expected, last_row", [
    ((), {"train.csv": "3df77139b203a439afb04ebafaa415423bc4315a117eee0645794229ed2d6e04",
          "best.pt": "21a87c2cdb02137e74bcca19a5e62db9d1ee1e97826af3df0d5e7cf0870513db",
          "last.pt": "3f8ba43eb51382d90a2c1af1bdedd2acdaa861816295588499a85c50dd736edf"},
     {"update": "3", "policy_loss": "-9.249278468814737e-05", "value_loss": "800103.26171875",
      "entropy": "1.6093799620866776", "approx_kl": "2.8069397306484944e-07", "validation_cost": "3.7345"}),
    # The paper's four envs, a rollout that is not a whole number of minibatches, three epochs.
    (("trainer.num_envs=4", "trainer.num_steps=32", "trainer.update_epochs=3"),
     {"train.csv": "aaa10bba7b9be98e44d3e248a110325b5ad7abd774481173e1974ec5ea506db6",
      "best.pt": "8bb7d983be5c1faffd62ecf7e57216cb6b62b1463af89515e1be3e0cc55df8c6",
      "last.pt": "8bb7d983be5c1faffd62ecf7e57216cb6b62b1463af89515e1be3e0cc55df8c6"},
     {"update": "3", "policy_loss": "4.295171000497551e-06", "value_loss": "849177.9427083334",
      "entropy": "1.6093752086162567", "approx_kl": "2.2595659362097582e-08", "validation_cost": "3.324"}),
])
def test_a_seeded_training_gives_the_pinned_train_csv_and_weights(compose_cfg, tmp_path, extra, expected, last_row):
    trained_agent(build(compose_cfg(*SHORT, *extra)), tmp_path, False)
    found, rows = digests(tmp_path)
    assert {key: rows[-1][key] for key in last_row} == last_row
    assert found == expected
