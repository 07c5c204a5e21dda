"""The HeuRAL-MATE actor-critic network (paper section 5.2, Figure 2; docs/model.md, The agent).

Robots and LA tasks are encoded row by row by small shared MLPs and pooled by learned
attention weights, so the network is a function of the *sets* of robots and tasks: its
size does not depend on the fleet size N or the LA length K, shuffling the robots changes
nothing, and permuting the LA slots permutes the logits the same way. Robots with
robot_mask 0 are left out of the pooled sum, which is what lets one trained agent run any
fleet up to the N it was built for; the paper's own trick (absent robots present, with a
huge wait) goes through the same code with mask 1.
"""

import numpy as np
from scipy.special import expit
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from heural.sim.env.observation import task_features


def _encoder(features: int, hidden: int) -> nn.Sequential:
    """E = W2 ReLU(W1 F): the paper's two embedding layers [features, hidden, hidden]."""
    return nn.Sequential(nn.Linear(features, hidden), nn.ReLU(), nn.Linear(hidden, hidden))


def _attention(hidden: int) -> nn.Sequential:
    """a = Sigmoid(W4 Tanh(W3 E)): one weight in (0, 1) per row, the paper's [hidden, hidden, 1] layers."""
    return nn.Sequential(nn.Linear(hidden, hidden), nn.Tanh(), nn.Linear(hidden, 1), nn.Sigmoid())


def _head(inputs: int, head: int) -> nn.Sequential:
    """W2 ReLU(W1 x) to one number: the slot logit [3 hidden, head, 1] and the value [2 hidden, head, 1]."""
    return nn.Sequential(nn.Linear(inputs, head), nn.ReLU(), nn.Linear(head, 1))


class HeuralNet(nn.Module):
    """Logits over the K LA slots and the state value, from the observation of `observe`.

    With E^R_j and E^P_i the robot and task embeddings and a_j, a_i their attention
    weights, slot i's logit is W2 ReLU(W1 (sum_j m_j a_j E^R_j, sum_i a_i E^P_i, E^P_i)),
    m_j the robot mask, and the value is the same kind of head on the two pooled vectors.
    The paper's widths are hidden 16 and head 8; they are arguments for a width ablation,
    and `heuristic` widens the task rows by select_robot's estimates (an observation ablation).
    Biases are kept on every layer (the paper's equations leave them out, as is usual).
    """

    def __init__(self, robot_features: int, hidden: int, head: int, heuristic: bool):
        super().__init__()
        if robot_features not in (3, 4):
            raise ValueError(f"robot_features={robot_features}: 3 without charging, 4 with it")
        self.robot_features, self.hidden, self.head, self.heuristic = robot_features, hidden, head, heuristic
        self.robot_encoder = _encoder(robot_features, hidden)
        self.robot_attention = _attention(hidden)
        self.task_encoder = _encoder(task_features(heuristic), hidden)
        self.task_attention = _attention(hidden)
        self.slot_head = _head(3 * hidden, head)
        self.value_head = _head(2 * hidden, head)
        # The parameters stay the same objects (load_state_dict copies into them), so their index can be kept.
        self._layers = linear_layers(self, _BLOCKS)

    def forward(self, obs: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """(logits [B, K], value [B]) from tasks [B, K, T], robots [B, N, F], robot_mask [B, N].

        T is 6, or 9 with `heuristic`. An unbatched observation (tasks [K, T], ...) gives logits [K] and a 0-d value.
        """
        return batched(lambda *x: heural_forward(TORCH_OPS, self._layers, *x),
                       (obs["tasks"], obs["robots"], obs["robot_mask"]), item_dims=2)

    def inference(self) -> "CompiledPolicy":
        """The network's logits for one observation at a time, as one compiled kernel
        (heural.agent.compiled): torch's per-operation overhead, and numpy's, cost more than the
        math for a batch of one. A copy of the weights as they are now."""
        from heural.agent.compiled import CompiledPolicy

        return CompiledPolicy(numpy_layers(self._layers))


_BLOCKS = ("robot_encoder", "robot_attention", "task_encoder", "task_attention", "slot_head", "value_head")


def linear_layers(module: nn.Module, blocks: tuple[str, ...]) -> dict[str, tuple[Tensor, Tensor]]:
    """(weight, bias) of the two linear layers of each Linear-activation-Linear block, as `<block>.0`
    and `<block>.2`: the names a forward written once reads its weights by."""
    return {f"{name}.{i}": (block[i].weight, block[i].bias) for name in blocks
            for block in (getattr(module, name),) for i in (0, 2)}


def numpy_layers(layers: dict[str, tuple[Tensor, Tensor]]) -> dict:
    """A numpy copy of `linear_layers`, each weight transposed as NUMPY_OPS' linear and the compiled
    kernel (heural.agent.compiled) take it."""
    with torch.no_grad():
        return {key: (w.numpy().T.copy(), b.numpy().copy()) for key, (w, b) in layers.items()}


def batched(forward, inputs: tuple[Tensor, ...], item_dims: int) -> tuple[Tensor, Tensor]:
    """`forward(*inputs)` on a batch; inputs whose first has `item_dims` dimensions are one
    observation, run as a batch of one and returned without the batch dimension."""
    if inputs[0].dim() != item_dims:
        return forward(*inputs)
    logits, value = forward(*(x.unsqueeze(0) for x in inputs))
    return logits.squeeze(0), value.squeeze(0)


class Ops:
    """The few operations a forward needs (`heural_forward`, heural.agent.pairnet), for one array library."""

    def __init__(self, linear, relu, tanh, sigmoid, cat, broadcast_to):
        self.linear, self.relu, self.tanh, self.sigmoid = linear, relu, tanh, sigmoid
        self.cat, self.broadcast_to = cat, broadcast_to


TORCH_OPS = Ops(F.linear, torch.relu, torch.tanh, torch.sigmoid, lambda xs: torch.cat(xs, dim=-1),
                torch.broadcast_to)
# numpy's linear takes the weight already transposed (numpy_layers stores it so): PairNet's decisions.
# The sigmoid is scipy's expit, which stays positive down to where torch's does (about -88 in float32):
# 0.5 (tanh(x / 2) + 1) is exactly 0 below about -17, and an attention whose every gate is 0 divides
# 0 by 0 (PairNet's robot attention), a NaN logit that argmax would then take.
NUMPY_OPS = Ops(lambda x, wt, b: x @ wt + b, lambda x: np.maximum(x, 0), np.tanh, expit,
                lambda xs: np.concatenate(xs, axis=-1), np.broadcast_to)


def heural_forward(ops: Ops, layers: dict, tasks, robots, mask):
    """The network of HeuralNet's docstring on `ops`' arrays: (logits [B, K], value [B]).
    heural.agent.compiled.heural_logits is its slot logits for one observation, compiled."""
    def mlp(x, name, last=None):
        x = ops.linear(x, *layers[f"{name}.0"])
        x = ops.tanh(x) if last is not None else ops.relu(x)
        x = ops.linear(x, *layers[f"{name}.2"])
        return x if last is None else last(x)

    e_r = mlp(robots, "robot_encoder")
    e_p = mlp(tasks, "task_encoder")
    # Masked robots get weight 0, so they add nothing to the robot sum whatever their features.
    a_r = mlp(e_r, "robot_attention", ops.sigmoid) * mask[..., None]
    a_p = mlp(e_p, "task_attention", ops.sigmoid)
    pooled = ops.cat([(a_r * e_r).sum(1), (a_p * e_p).sum(1)])
    b, k, hidden = e_p.shape
    per_slot = ops.cat([ops.broadcast_to(pooled[:, None, :], (b, k, pooled.shape[-1])), e_p])
    logits = ops.linear(ops.relu(ops.linear(per_slot, *layers["slot_head.0"])), *layers["slot_head.2"])[..., 0]
    v = ops.linear(ops.relu(ops.linear(pooled, *layers["value_head.0"])), *layers["value_head.2"])[..., 0]
    return logits, v


def parameter_count(module: nn.Module) -> int:
    """The number of trainable parameters of `module`."""
    return sum(p.numel() for p in module.parameters() if p.requires_grad)


def describe(module: HeuralNet) -> str:
    """One line for the trainer's log: the parameter count and the widths."""
    return (f"HeuralNet: {parameter_count(module):,} parameters (robot features {module.robot_features}, "
            f"hidden {module.hidden}, head {module.head}{', heuristic task features' if module.heuristic else ''})")
