"""The networks' slot logits for one decision as one compiled kernel each (HeuralNet.inference,
PairNet.inference).

At decision time a network sees a single observation: K = 5 task rows, N = 10 robot rows,
widths 16 and 8 (PairNet: 32 and 16). For such sizes the arithmetic is a few thousand flops
and numpy's cost is its per-call overhead, some 35 calls of about a microsecond each; one
numba kernel does the same layers in a few microseconds. It computes in float32 as numpy
does, but sums its products in another order (its own loops; BLAS for PairNet's pair rows),
so the logits agree with the torch forward to float32 rounding (the tolerance
tests/agent/test_network.py holds them to), not to the bit; the greedy choice is the same
wherever two slots' logits are not within that rounding of each other. HeuralNet's rows go
through the layers one by one, so the copies of slot 0 that pad the LA get slot 0's logit
exactly and a tie among them goes to slot 0 itself."""

import numpy as np
from numba import njit

# The blocks whose layers the slot logits read, in the kernel's argument order.
LOGIT_LAYERS = tuple(f"{block}.{i}" for block in ("robot_encoder", "robot_attention", "task_encoder",
                                                    "task_attention", "slot_head") for i in (0, 2))
PAIR_LOGIT_LAYERS = tuple(f"{block}.{i}" for block in ("pair_encoder", "robot_attention", "slot_encoder", "slot_head")
                          for i in (0, 2))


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
def _dense_blas(x, wt, b, activation):
    """`_dense` as one BLAS product (numba's np.dot): for PairNet's K N pair rows it outruns the loop, and
    rows rounded apart there matter not (copies of slot 0 are ruled out by their logit's COPY_LOGIT)."""
    return _activate(np.dot(np.ascontiguousarray(x), wt), b, activation)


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
def _encode_blas(x, w1, b1, w2, b2):
    """`_encode` through `_dense_blas`."""
    return _dense_blas(_dense_blas(x, w1, b1, RELU), w2, b2, IDENTITY)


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
def _attend_blas(e, w3, b3, w4, b4):
    """`_attend` through `_dense_blas`."""
    return _sigmoid(_dense_blas(_dense_blas(e, w3, b3, TANH), w4, b4, IDENTITY))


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


@njit(cache=True)
def pair_logits(pairs, slots, real, copy_logit, pw1, pb1, pw2, pb2, aw1, ab1, aw2, ab2,
                ew1, eb1, ew2, eb2, sw1, sb1, sw2, sb2):
    """PairNet's slot logits for pairs [K, N, P], slots [K, S], real [K] (heural.agent.pairnet's docstring):
    h_ij = W2 ReLU(W1 [P_ij, S_i]), g_i = sum_j a_ij h_ij / sum_j a_ij, b_i = h_ij* (column 5 of P marks
    select_robot's robot j*), e_i = W6 ReLU(W5 [g_i, b_i, S_i]), c the mean of e over the real slots, and
    slot i's logit W8 ReLU(W7 [e_i, c]), plus `copy_logit` for a copy: float32 [K]."""
    k, n, p = pairs.shape
    s = slots.shape[1]
    hidden = pw2.shape[1]
    per_pair = np.empty((k * n, p + s), dtype=np.float32)
    for i in range(k):
        for j in range(n):
            per_pair[i * n + j, :p] = pairs[i, j]
            per_pair[i * n + j, p:] = slots[i]
    h = _encode_blas(per_pair, pw1, pb1, pw2, pb2)
    a = _attend_blas(h, aw1, ab1, aw2, ab2)
    per_slot = np.empty((k, 2 * hidden + s), dtype=np.float32)
    for i in range(k):
        a_sum = np.float32(0.0)
        for j in range(n):
            a_sum += a[i * n + j]
        for c in range(hidden):
            attended = np.float32(0.0)
            chosen = np.float32(0.0)
            for j in range(n):
                attended += a[i * n + j] * h[i * n + j, c]
                chosen += pairs[i, j, 5] * h[i * n + j, c]
            per_slot[i, c] = attended / a_sum
            per_slot[i, hidden + c] = chosen
        per_slot[i, 2 * hidden:] = slots[i]
    e = _encode(per_slot, ew1, eb1, ew2, eb2)
    both = np.empty((k, 2 * hidden), dtype=np.float32)
    n_real = np.float32(0.0)
    for i in range(k):
        n_real += real[i]
    for c in range(hidden):
        context = np.float32(0.0)
        for i in range(k):
            context += real[i] * e[i, c]
        for i in range(k):
            both[i, c] = e[i, c]
            both[i, hidden + c] = context / n_real
    logits = _encode(both, sw1, sb1, sw2, sb2)[:, 0]
    return logits + (np.float32(1.0) - real) * np.float32(copy_logit)


class CompiledPolicy:
    """HeuralNet's slot logits for one observation through `heural_logits` (HeuralNet.inference)."""

    def __init__(self, layers: dict):
        """`layers`: heural.agent.network.numpy_layers of the network's weights."""
        self.weights = tuple(np.ascontiguousarray(a, dtype=np.float32) for key in LOGIT_LAYERS for a in layers[key])

    def logits(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """float32 [K] from one observation of `heural.sim.observation.observe`."""
        return heural_logits(obs["tasks"], obs["robots"], obs["robot_mask"], *self.weights)


class CompiledPairNet:
    """PairNet's slot logits for one observation through `pair_logits` (PairNet.inference)."""

    def __init__(self, layers: dict, copy_logit: float):
        """`layers`: heural.agent.network.numpy_layers of the network's weights; `copy_logit`:
        heural.agent.pairnet.COPY_LOGIT, added to the logit of a copy of slot 0."""
        self.copy_logit = copy_logit
        self.weights = tuple(np.ascontiguousarray(a, dtype=np.float32) for key in PAIR_LOGIT_LAYERS
                             for a in layers[key])

    def logits(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """float32 [K] from one `heural.agent.pairnet.observe_pairs` observation."""
        return pair_logits(obs["pairs"], obs["slots"], obs["real"], self.copy_logit, *self.weights)
