"""heural's warehouse as a Gymnasium environment by id, for RL code outside heural.

`import heural` registers `heural/Warehouse-v0` (heural/__init__.py), so that

    env = gymnasium.make("heural/Warehouse-v0", layout="open64", fleet=10, la=5, charging=True,
                         tasks=505, dataset="gauss")

builds the env `python -m heural.run` trains on, and `gymnasium.make_vec` builds several.
Its keyword arguments are the run's config keys (WarehouseEnv's docstring, "Arguments");
each left out takes the config's default, and `overrides` sets any other key in Hydra's
override grammar. `make_env(cfg)` builds the same env from a config already composed.
"""

from heural.agent.settings import AgentSpec
from heural.build import build
from heural.compose import compose
from heural.sim.env.environment import WarehouseEnv

ENV_ID = "heural/Warehouse-v0"


def make_env(cfg) -> WarehouseEnv:
    """The env of a composed run config: its floor, rules, fleet and task count, its training dataset,
    and the observation of its agent (policy=ppo's settings; for another policy, the agent's defaults)."""
    run = build(cfg)
    spec = run.config.policy
    return (spec if isinstance(spec, AgentSpec) else AgentSpec()).env(run.setup, run.config.dataset)


def warehouse(layout: str | None = None, fleet: int | None = None, la: int | None = None,
              charging: bool | None = None, tasks: int | None = None, dataset: str | None = None,
              overrides: list[str] = ()) -> WarehouseEnv:
    """heural/Warehouse-v0's entry point: the env of the run config with these keys set (None: the default)."""
    given = {"layout": layout, "fleet": fleet, "la": la, "charging": charging, "tasks": tasks, "dataset": dataset}
    lines = [f"{key}={str(value).lower() if isinstance(value, bool) else value}"
             for key, value in given.items() if value is not None]
    return make_env(compose([*lines, *overrides]))
