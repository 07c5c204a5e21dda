"""Live training curves: train.csv's columns as TensorBoard scalars (`logger=tensorboard`).

The tags are CleanRL's where it has the figure (`charts/episodic_return`, `losses/*`,
`charts/SPS`), so a TensorBoard page of a CleanRL run and of a heural run read alike; the
warehouse's own figures are under `heural/`. The x axis is the episode, as in train.csv and
Figure 3. Rows are written when train.csv gets them (after the checkpoint that counts
them); as train.csv is, a resumed run's curves are rewritten from its checkpoint's rows (the
earlier events purged), so they hold each episode once, whenever the run was killed.
"""

from dataclasses import dataclass
from pathlib import Path

from heural.checks import one_of

# The folder of the event files in the run directory.
FOLDER = "tensorboard"
# train.csv's columns (heural.agent.train.COLUMNS) but the episode, the x axis, as tags.
TAGS = {
    "return": "charts/episodic_return",
    "policy_loss": "losses/policy_loss",
    "value_loss": "losses/value_loss",
    "entropy": "losses/entropy",
    "approx_kl": "losses/approx_kl",
    "clipfrac": "losses/clipfrac",
    "explained_variance": "losses/explained_variance",
    "steps_per_s": "charts/SPS",
    "update": "charts/update",
    "wall_s": "charts/wall_s",
    "cost": "heural/cost",
    "trto": "heural/trto",
    "ttgt": "heural/ttgt",
    "penalty": "heural/penalty",
    "makespan": "heural/makespan",
    "validation_cost": "heural/validation_cost",
}


class Scalars:
    """TensorBoard event files in `folder` of train.csv's rows, starting with `rows` (a resumed run's, which
    replace every event written before)."""

    def __init__(self, folder: Path, rows: list[dict]):
        # Imported here: only a run with logger=tensorboard needs tensorboard.
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(log_dir=str(folder), purge_step=1 if rows else None)
        self.write(rows)

    def write(self, rows: list[dict]) -> None:
        """One scalar per tag and episode (an empty validation cost is left out), flushed for a live view."""
        for row in rows:
            for column, tag in TAGS.items():
                if row[column] != "":
                    self.writer.add_scalar(tag, row[column], global_step=row["episode"])
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()
