"""HeuralNet's slot logits for one decision as one compiled kernel (HeuralNet.inference).

At decision time the network sees a single observation: K = 5 task rows, N = 10 robot rows,
widths 16 and 8. For such sizes the arithmetic is a few thousand flops and numpy's cost is
its per-call overhead, some 35 calls of about a microsecond each; one numba kernel does the
same layers in a few microseconds. It computes in float32 as numpy does, but sums its
products in its own order, so the logits agree with the torch forward to float32 rounding
(the tolerance tests/agent/test_network.py holds them to), not to the bit; the greedy choice
is the same wherever two slots' logits are not within that rounding of each other (every
committed checkpoint of the paper's agent chooses as it did in numpy). The rows go through
the layers one by one, so the copies of slot 0 that pad the LA get slot 0's logit exactly and
a tie among them goes to slot 0 itself.

PairNet decides in numpy (heural.agent.pairnet.NumpyPairNet): a kernel of its layers summed
in another order than numpy's BLAS flipped near-tied choices of its committed checkpoints."""

import numpy as np
from numba import njit

# The blocks whose layers the slot logits read, in the kernel's argument order.
LOGIT_LAYERS = tuple(f"{block}.{i}" for block in ("robot_encoder", "robot_attention", "task_encoder",
                                                    "task_attention", "slot_head") for i in (0, 2))


# Activation codes of `_dense`.
IDENTITY, RELU, TANH = 0, 1, 2


@njit(cache=True)
def _dense(x, wt, b, activation):
    """activation(x wt + b) for rows x [R, I], wt [I, O] (the weight transposed), in float32, row by row:
    each output summed over i in order, so equal rows give equal outputs (a BLAS product may round them
    apart), the loop over the outputs innermost so that it runs along wt's rows in SIMD lanes."""
    out = np.zeros((x.shape[0], wt.shape[1]), dtype=np.float32)
    for r in range(x.shape[0]):
        for i in range(x.shape[1]):
            xi = x[r, i]
            for o in range(wt.shape[1]):
                out[r, o] += xi * wt[i, o]
    return _activate(out, b, activation)


@njit(cache=True)
def _activate(out, b, activation):
    """out <- activation(out + b), row by row, in place; returns out."""
    for r in range(out.shape[0]):
        for o in range(out.shape[1]):
            v = out[r, o] + b[o]
            if activation == RELU:
                v = max(v, np.float32(0.0))
            elif activation == TANH:
                v = np.tanh(v)
            out[r, o] = v
    return out


@njit(cache=True)
def _encode(x, w1, b1, w2, b2):
    """E = W2 ReLU(W1 F): an embedding block (heural.agent.network._encoder)."""
    return _dense(_dense(x, w1, b1, RELU), w2, b2, IDENTITY)


@njit(cache=True)
def _sigmoid(z):
    """Sigmoid of z [R, 1] as [R]: (tanh(z / 2) + 1) / 2, which stays finite for any z."""
    out = np.empty(z.shape[0], dtype=np.float32)
    half = np.float32(0.5)
    for r in range(z.shape[0]):
        out[r] = half * (np.tanh(half * z[r, 0]) + np.float32(1.0))
    return out


@njit(cache=True)
def _attend(e, w3, b3, w4, b4):
    """a = Sigmoid(W4 Tanh(W3 E)) [R]: one attention weight per row (heural.agent.network._attention)."""
    return _sigmoid(_dense(_dense(e, w3, b3, TANH), w4, b4, IDENTITY))


@njit(cache=True)
def heural_logits(tasks, robots, mask, rw1, rb1, rw2, rb2, raw1, rab1, raw2, rab2,
                  tw1, tb1, tw2, tb2, taw1, tab1, taw2, tab2, sw1, sb1, sw2, sb2):
    """Slot i's logit W2 ReLU(W1 (sum_j m_j a_j E^R_j, sum_i a_i E^P_i, E^P_i)) for tasks [K, T], robots
    [N, F], robot_mask m [N] (HeuralNet's docstring): float32 [K]."""
    e_r = _encode(robots, rw1, rb1, rw2, rb2)
    e_p = _encode(tasks, tw1, tb1, tw2, tb2)
    a_r = _attend(e_r, raw1, rab1, raw2, rab2)
    a_p = _attend(e_p, taw1, tab1, taw2, tab2)
    k, hidden = e_p.shape
    per_slot = np.empty((k, 3 * hidden), dtype=np.float32)
    for h in range(hidden):
        robot_sum = np.float32(0.0)
        for j in range(e_r.shape[0]):
            robot_sum += a_r[j] * mask[j] * e_r[j, h]
        task_sum = np.float32(0.0)
        for i in range(k):
            task_sum += a_p[i] * e_p[i, h]
        for i in range(k):
            per_slot[i, h] = robot_sum
            per_slot[i, hidden + h] = task_sum
            per_slot[i, 2 * hidden + h] = e_p[i, h]
    return _dense(_dense(per_slot, sw1, sb1, RELU), sw2, sb2, IDENTITY)[:, 0]


class CompiledPolicy:
    """HeuralNet's slot logits for one observation through `heural_logits` (HeuralNet.inference)."""

    def __init__(self, layers: dict):
        """`layers`: heural.agent.network.numpy_layers of the network's weights."""
        self.weights = tuple(np.ascontiguousarray(a, dtype=np.float32) for key in LOGIT_LAYERS for a in layers[key])

    def logits(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """float32 [K] from one observation of `heural.sim.env.observation.observe`."""
        return heural_logits(obs["tasks"], obs["robots"], obs["robot_mask"], *self.weights)
