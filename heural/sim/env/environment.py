"""The Gymnasium environment around `Warehouse`: one step is one task-allocation decision."""

import math

import gymnasium as gym
from gymnasium import spaces

from heural.errors import ConfigError
from heural.sim.world.datasets import generate
from heural.sim.env.observation import observation_space, observe
from heural.sim.world.settings import ABSENT_MODES, DatasetConfig
from heural.sim.setup import Setup
from heural.sim.episode.view import WarehouseView
from heural.sim.episode.warehouse import Warehouse


class WarehouseEnv(gym.Env):
    """
    ## Description

    The task allocation of HeuRAL-MATE (docs/model.md, The episode loop). Tasks arrive in a warehouse
    and wait in a look-ahead queue (LA) of K slots; each time a decision is due (a robot
    finished a task, or tasks arrived while robots are idle) the agent picks one LA slot,
    and `select_robot` gives that task to the robot that would finish it earliest. The
    simulator then runs, robots moving on space-time A* paths, until the next decision.
    One episode is one task list, drawn afresh from `dataset_cfg` at every reset.

    ## Action Space

    `Discrete(K)`, K = `params.la`: the LA slot to take. When the LA holds fewer than K
    tasks the free slots are copies of the oldest one; choosing a copy chooses that task.

    ## Observation Space

    A `Dict` (see `heural.sim.env.observation`), N = `max_robots`:

    | Key          | Shape            | Features                                                            |
    |--------------|------------------|---------------------------------------------------------------------|
    | `tasks`      | (K, 6)           | ox/W, oy/H, dx/W, dy/H, d(o, d)/(W + H), (now - t_stamp)/time_scale |
    | `robots`     | (N, 4) or (N, 3) | x/W, y/H, max(free_at - now, 0)/time_scale, SOC/100 (charging only) |
    | `robot_mask` | (N,)             | 1 for a robot of the fleet, 0 for a padding row                     |

    With `heuristic=True` `tasks` has 3 more columns, `select_robot`'s estimates for the
    task (start wait, delivery time, TRTO; see `heural.sim.env.observation`).

    With `absent="wait"` padding rows are present robots (mask 1) at (0, 0) with SOC 1
    and a wait of `ABSENT_WAIT`, the paper's way to run a smaller fleet.

    ## Rewards

    Equation 1, unshaped: `r = -(TRTO + alpha * TTGT + beta * penalty)` for the chosen
    task and robot, so the episode return is minus the episode cost the tables report.
    Reward shaping for training belongs in a wrapper, not here.

    ## Episode End

    Terminated when every task has been delivered, after the last decision; the final
    observation repeats the last decision's. Never truncated: a robot stuck past
    `params.planner.stuck_bound` raises `heural.sim.motion.traffic.Stuck` instead.

    ## Info

    Every step: `trto`, `ttgt`, `penalty`, `cost` (this step's cost, -reward), `t`,
    `task`, `robot`; the last step also `summary`, `Warehouse.summary()` (not `episode`,
    which Gymnasium's RecordEpisodeStatistics writes). `view` is the decision due now (the
    `heural.sim.episode.view.WarehouseView` the observation was made from), for wrappers.

    ## Arguments

    After `import heural`, `gymnasium.make("heural/Warehouse-v0", **kwargs)` (and
    `gymnasium.make_vec`) builds it from the run's config (heural.envs); each keyword left
    out takes the config's default:

    * `layout`: the floor, an option of the `layout` group: `"open64"` (the default, the
      paper's), `"sorting64"`, or `"movingai"` with `overrides=["layout.map=PATH"]`.
    * `fleet`: robots N (10).
    * `la`: look-ahead slots K, the number of actions (5).
    * `charging`: robots discharge, go to docks and charge (True).
    * `tasks`: tasks per episode (505).
    * `dataset`: the arrival distribution of the task lists, an option of the `dataset` group:
      `"gauss"` (the default), `"uniform"`, `"gauss_moderate"`.
    * `overrides`: any other config key in Hydra's override grammar, e.g.
      `["battery.discharge_per_move=0.1", "reward.alpha=0.5", "policy.task_features=heuristic"]`;
      `policy.max_robots`, `policy.time_scale`, `policy.absent` and `policy.task_features`
      set the observation's arguments below.

    `heural.make_env(cfg)` builds it from a config composed as `python -m heural.run`
    composes it. The class itself takes:

    * `setup`: the run's floor, distances, rules (`SimParams`: K, charging, reward constants,
      battery), fleet size and tasks per episode (`heural.sim.setup.Setup`).
    * `dataset_cfg`: the `dataset` option the task lists are drawn from (heural.sim.world.settings).
    * `max_robots`: robot rows of the observation (default `fleet`), so one network can
      run any fleet up to it.
    * `time_scale`: seconds per unit of the time features.
    * `absent`: `"mask"` or `"wait"`, how rows beyond the fleet are shown.
    * `heuristic`: add select_robot's estimates to the task features.

    `reset(options={"dataset": ds})` runs the given `Dataset` instead of drawing one.
    """

    metadata = {"render_modes": []}

    def __init__(self, setup: Setup, dataset_cfg: DatasetConfig, *, max_robots: int | None = None,
                 time_scale: float = 100.0, absent: str = "mask", heuristic: bool = False):
        params, fleet = setup.params, setup.fleet
        max_robots = fleet if max_robots is None else max_robots
        if max_robots < fleet:
            raise ConfigError(f"env: max_robots={max_robots} is below fleet={fleet}; allowed max_robots >= fleet")
        if absent not in ABSENT_MODES:
            raise ConfigError(f"env: absent={absent!r} is unknown; allowed {', '.join(ABSENT_MODES)}")
        if not (math.isfinite(time_scale) and time_scale > 0):
            raise ConfigError(f"env: time_scale={time_scale!r}; allowed a finite number > 0")
        self.warehouse = Warehouse(setup)
        self.dataset_cfg = dataset_cfg
        self.n_tasks = setup.n_tasks
        self.max_robots = max_robots
        self.time_scale = time_scale
        self.absent = absent
        self.heuristic = heuristic
        self.action_space = spaces.Discrete(params.la)
        self.observation_space = observation_space(params.la, max_robots, params.charging, heuristic)
        self._last_obs = None
        self.view: WarehouseView | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        wh = self.warehouse
        dataset = (options or {}).get("dataset")
        if dataset is None:
            dataset = generate(self.dataset_cfg, self.n_tasks, wh.layout, wh.n, wh.params.charging,
                               seed=int(self.np_random.integers(2**63 - 1)))
        elif len(dataset.robots) != wh.n:
            raise ConfigError(f"env: the dataset holds {len(dataset.robots)} robots but fleet={wh.n}")
        wh.reset(dataset)
        wh.next_decision()
        self._last_obs = self._observe()
        return self._last_obs, {}

    def step(self, action):
        if self._last_obs is None:
            raise RuntimeError("WarehouseEnv.step: call reset() first (and again after an episode ends)")
        wh = self.warehouse
        # The decision's view: estimates the observation computed are not computed again.
        decision = wh.decide(int(action), self.view)
        cost = decision.cost
        info = {"trto": cost.trto, "ttgt": cost.ttgt, "penalty": cost.penalty, "cost": cost.total,
                "t": decision.t, "task": decision.task, "robot": decision.robot}
        terminated = not wh.next_decision()
        if terminated:
            info["summary"] = wh.summary()
            obs = {key: value.copy() for key, value in self._last_obs.items()}
            self._last_obs = None
        else:
            obs = self._last_obs = self._observe()
        return obs, -cost.total, terminated, False, info

    def state_dict(self) -> dict:
        """The episode under way (None once it ended) and the generator that draws the next task
        lists: what a training checkpoint keeps so that a resumed run continues exactly."""
        return {"rng": self.np_random.bit_generator.state,
                "warehouse": None if self._last_obs is None else self.warehouse.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.np_random.bit_generator.state = state["rng"]
        if state["warehouse"] is None:
            self._last_obs, self.view = None, None
        else:
            self.warehouse.load_state_dict(state["warehouse"])
            self._last_obs = self._observe()

    def _observe(self):
        self.view = self.warehouse.view()
        return observe(self.view, self.max_robots, self.time_scale, self.absent, self.heuristic)
