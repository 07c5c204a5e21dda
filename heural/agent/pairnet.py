"""PairNet: a policy network that sees every (LA task, robot) pair, as `select_robot` does.

The paper's network sums the robots into one vector before it meets a task, so it cannot
tell which robot is near which task; bruteforce and the rollout planner decide on exactly
that. PairNet's input is one row per (slot i, robot j) built from select_robot's estimates
(`pair_features`), and one row per slot (`slot_features`):

- each pair row, with its slot's row, is embedded, h_ij = W2 ReLU(W1 [P_ij, S_i]);
- attention across the robots of each task, g_i = sum_j a_ij h_ij / sum_j a_ij with
  a_ij = Sigmoid(W4 Tanh(W3 h_ij)), and the pair select_robot would really form, b_i = h_ij*;
- a slot embedding e_i = W6 ReLU(W5 [g_i, b_i, S_i]), and the mean over the real slots, c;
- slot i's logit W8 ReLU(W7 [e_i, c]); copies of slot 0 (the LA's padding) get -1e9, so the
  policy spreads over distinct tasks; the value W10 ReLU(W9 c).

It is a function of the set of robots (any fleet size, no padding) and permutes with the
LA's slots. `pair_forward` is written once for torch (training) and numpy (deciding: for one
decision numpy is some 10 x faster than torch's per-operation overhead); its features are
filled by compiled kernels (`fill_pair_features`, `fill_slot_features`), to the bit as numpy
computed them.
"""

import numpy as np
from numba import njit
from torch import Tensor, nn

from heural.agent.network import NUMPY_OPS, TORCH_OPS, Ops, batched, linear_layers, numpy_layers, parameter_count
from heural.sim.episode.view import DecisionView

# Columns of `pair_features` and `slot_features`.
PAIR_FEATURES = 13
SLOT_FEATURES = 11
# Added to the logit of a copy of slot 0: it is never chosen apart from slot 0 itself.
COPY_LOGIT = -1e9


def pair_features(view: DecisionView, time_scale: float) -> np.ndarray:
    """float32 [K, N, 13]: select_robot's estimates for every (slot i, robot j), times in time_scale units.

    0 start wait (t_exec - now); 1 delivery (completion - now); 2 TRTO / (W + H); 3 completion
    minus the task's best robot's; 4 completion minus the best pair's (bruteforce's); 5 j is
    select_robot's robot for i; 6 j would charge first; 7 SOC at delivery / 100 (1 without
    charging); 8 j's wait until it is free; 9 the real slots whose best robot is j, / K; 10, 11
    the cell j is free on, x/W and y/H; 12 what taking j for i costs the other real tasks whose
    best robot is j: the sum of their second-best minus best completions.
    """
    est, robots = view.estimates, view.robots
    k, n = est.completion.shape
    out = np.empty((k, n, PAIR_FEATURES), dtype=np.float32)
    fill_pair_features(out, view.t, est.t_exec, est.completion, est.trto, est.end_soc, est.dock, robots.free_at,
                       view.grid.xy[robots.end_cell], view.slots, view.la_size, view.grid.width, view.grid.height,
                       float(time_scale), view.params.charging)
    return out


@njit(cache=True)
def fill_pair_features(out, t, t_exec, completion, trto, end_soc, dock, free_at, end_xy, slots, la_size, width,
                       height, time_scale, charging):
    """pair_features' 13 columns into out [K, N, 13]. The claims and their losses are integer steps, summed
    exactly; each feature is then one float64 operation rounded to float32."""
    k, n = completion.shape
    best = np.zeros(k, dtype=np.int64)
    loss = np.zeros(k, dtype=np.int64)
    owned = np.zeros(n, dtype=np.int64)
    lowest_real = completion[0, 0]
    for i in range(k):
        for j in range(n):
            if completion[i, j] < completion[i, best[i]]:
                best[i] = j
        # The second-best completion (the best again on a tie; the best itself for a fleet of one).
        second = completion[i, best[i]]
        if n > 1:
            second = completion[i, 1 if best[i] == 0 else 0]
            for j in range(n):
                if j != best[i] and completion[i, j] < second:
                    second = completion[i, j]
        if i < la_size:
            owned[best[i]] += 1
            loss[i] = second - completion[i, best[i]]
            for j in range(n):
                lowest_real = min(lowest_real, completion[i, j])
    # What robot j's claims cost the real tasks it is best for; slot i leaves out its own task's.
    claimed = np.zeros(n, dtype=np.int64)
    for i in range(min(la_size, k)):
        claimed[best[i]] += loss[i]
    for i in range(k):
        for j in range(n):
            own = 0
            for other in range(min(la_size, k)):
                if best[other] == j and slots[other] == slots[i]:
                    own += loss[other]
            out[i, j, 0] = (t_exec[i, j] - t) / time_scale
            out[i, j, 1] = (completion[i, j] - t) / time_scale
            out[i, j, 2] = trto[i, j] / (width + height)
            out[i, j, 3] = (completion[i, j] - completion[i, best[i]]) / time_scale
            out[i, j, 4] = (completion[i, j] - lowest_real) / time_scale
            out[i, j, 5] = 1.0 if j == best[i] else 0.0
            out[i, j, 6] = 1.0 if dock[i, j] >= 0 else 0.0
            # Without charging SOC stays at 100 % (the estimate still counts the moves).
            out[i, j, 7] = end_soc[i, j] / 100.0 if charging else 1.0
            out[i, j, 8] = max(free_at[j] - t, 0) / time_scale
            out[i, j, 9] = owned[j] / k
            out[i, j, 10] = end_xy[j, 0] / width
            out[i, j, 11] = end_xy[j, 1] / height
            out[i, j, 12] = (claimed[j] - own) / time_scale


def slot_features(view: DecisionView, time_scale: float) -> np.ndarray:
    """float32 [K, 11]: what each LA slot is, in time_scale units.

    0 age in the LA (now - t_stamp); 1 time left before the penalty, max(t_threshold - age, 0);
    2 past the threshold; 3 d(o, d) / (W + H); 4 a copy of slot 0; 5-8 origin and destination,
    x/W and y/H; 9 equation 1's step cost with select_robot's robot / time_scale (what
    greedy_cost ranks by); 10 real LA tasks / K. Nothing here depends on how long the episode
    is: an online allocator does not know how many tasks are still to come (docs/choices.md).
    """
    est, reward = view.estimates, view.params.reward
    out = np.empty((len(view.slots), SLOT_FEATURES), dtype=np.float32)
    fill_slot_features(out, view.t, view.t_stamp, est.completion, est.trto, est.t_exec, est.carry, view.origin_xy,
                       view.dest_xy, view.la_size, view.grid.width, view.grid.height, float(time_scale),
                       float(reward.alpha), float(reward.beta * reward.penalty), reward.t_threshold)
    return out


@njit(cache=True)
def fill_slot_features(out, t, t_stamp, completion, trto, t_exec, carry, origin_xy, dest_xy, la_size, width, height,
                       time_scale, alpha, beta_penalty, t_threshold):
    """slot_features' 11 columns into out [K, 11], each one float64 operation rounded to float32; the step
    cost is equation 1's, TRTO + alpha TTGT + beta penalty, summed in that order."""
    k = out.shape[0]
    per_cell = (1 / width, 1 / height)
    for i in range(k):
        j = 0
        for r in range(completion.shape[1]):
            if completion[i, r] < completion[i, j]:
                j = r
        age = t - t_stamp[i]
        late = age > t_threshold
        step = trto[i, j] + alpha * (t_exec[i, j] - t_stamp[i]) + beta_penalty * (1.0 if late else 0.0)
        out[i, 0] = age / time_scale
        out[i, 1] = max(t_threshold - age, 0) / time_scale
        out[i, 2] = 1.0 if late else 0.0
        out[i, 3] = carry[i] / (width + height)
        out[i, 4] = 1.0 if i >= la_size else 0.0
        for c in range(2):
            out[i, 5 + c] = origin_xy[i, c] * per_cell[c]
            out[i, 7 + c] = dest_xy[i, c] * per_cell[c]
        out[i, 9] = step / time_scale
        out[i, 10] = la_size / k


def soonest_robots(completion: np.ndarray, m: int) -> np.ndarray:
    """int64 [K, m]: per slot, the m robots select_robot would finish its task soonest with, soonest first
    (ties by robot index, so select_robot's own robot comes first)."""
    return np.argsort(completion, axis=1, kind="stable")[:, :m]


def observe_pairs(view: DecisionView, time_scale: float, shown: int | None = None) -> dict[str, np.ndarray]:
    """PairNet's input for one decision: `pairs` [K, M, 13], `slots` [K, 11], and `real` [K] (1 for an LA task,
    0 for a copy).

    M is the fleet, or with `shown` below it each slot's `shown` soonest robots (`soonest_robots`;
    PairSpec.rows says how many). At hundreds of robots most of them are far from any one task,
    and a decision, and a label's storage and fit, would otherwise grow with the fleet. The
    features are worked out over the whole fleet first, so columns 4, 9 and 12 still count every
    robot.
    """
    real = (np.arange(len(view.slots)) < view.la_size).astype(np.float32)
    pairs = pair_features(view, time_scale)
    if shown is not None and shown < pairs.shape[1]:
        pairs = np.take_along_axis(pairs, soonest_robots(view.estimates.completion, shown)[..., None], 1)
    return {"pairs": pairs, "slots": slot_features(view, time_scale), "real": real}


def pair_forward(ops: Ops, layers: dict, pairs, slots, real):
    """PairNet's forward (module docstring) on `ops`' arrays: (logits [B, K], value [B]).

    pairs [B, K, N, P], slots [B, K, S], real [B, K]; column 5 of `pairs` marks select_robot's robot.
    """
    def mlp(x, name, last=None):
        x = ops.linear(x, *layers[f"{name}.0"])
        x = ops.tanh(x) if last is not None else ops.relu(x)
        x = ops.linear(x, *layers[f"{name}.2"])
        return x if last is None else last(x)

    b, k, n, _ = pairs.shape
    per_pair = ops.cat([pairs, ops.broadcast_to(slots[:, :, None, :], (b, k, n, slots.shape[-1]))])
    h = mlp(per_pair, "pair_encoder")
    a = mlp(h, "robot_attention", ops.sigmoid)
    attended = (a * h).sum(2) / a.sum(2)
    chosen = (pairs[..., 5:6] * h).sum(2)
    e = mlp(ops.cat([attended, chosen, slots]), "slot_encoder")
    context = (real[..., None] * e).sum(1) / real.sum(1)[:, None]
    both = ops.cat([e, ops.broadcast_to(context[:, None, :], e.shape)])
    logits = mlp(both, "slot_head")[..., 0] + (1 - real) * COPY_LOGIT
    return logits, mlp(context, "value_head")[..., 0]


def _mlp(inputs: int, hidden: int, out: int, gate: bool = False) -> nn.Sequential:
    """Linear, ReLU (Tanh for an attention gate), Linear; the gate ends in a Sigmoid."""
    layers = [nn.Linear(inputs, hidden), nn.Tanh() if gate else nn.ReLU(), nn.Linear(hidden, out)]
    return nn.Sequential(*layers, nn.Sigmoid()) if gate else nn.Sequential(*layers)


_BLOCKS = ("pair_encoder", "robot_attention", "slot_encoder", "slot_head", "value_head")


class PairNet(nn.Module):
    """Logits over the K LA slots and a state value from `observe_pairs` (module docstring); widths `hidden`, `head`."""

    def __init__(self, hidden: int, head: int):
        super().__init__()
        self.hidden, self.head = hidden, head
        self.pair_encoder = _mlp(PAIR_FEATURES + SLOT_FEATURES, hidden, hidden)
        self.robot_attention = _mlp(hidden, hidden, 1, gate=True)
        self.slot_encoder = _mlp(2 * hidden + SLOT_FEATURES, hidden, hidden)
        self.slot_head = _mlp(2 * hidden, head, 1)
        self.value_head = _mlp(hidden, head, 1)
        # The parameters stay the same objects (load_state_dict copies into them), so their index can be kept.
        self._layers = linear_layers(self, _BLOCKS)

    def forward(self, obs: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """(logits [B, K], value [B]); an unbatched observation (pairs [K, N, P], ...) gives [K] and a 0-d value."""
        return batched(lambda *x: pair_forward(TORCH_OPS, self._layers, *x),
                       (obs["pairs"], obs["slots"], obs["real"]), item_dims=3)

    def inference(self) -> "NumpyPairNet":
        """The slot logits in numpy for one decision at a time (a copy of the weights as they are now)."""
        return NumpyPairNet(numpy_layers(self._layers))

    def describe(self) -> str:
        """One line for the trainer's log."""
        return f"PairNet: {parameter_count(self):,} parameters (hidden {self.hidden}, head {self.head})"


class NumpyPairNet:
    """PairNet's slot logits for one observation, in numpy (PairNet.inference)."""

    def __init__(self, layers: dict):
        self.layers = layers

    def logits(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """float32 [K] from one `observe_pairs` observation."""
        logits, _ = pair_forward(NUMPY_OPS, self.layers, obs["pairs"][None], obs["slots"][None], obs["real"][None])
        return logits[0]
