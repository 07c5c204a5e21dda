"""One gradient step of PPO's update: the global-norm clip, then fused Adam, without the per-call overhead.

An update runs 64 minibatches of 32 samples through a network of some 2,000 parameters, so
`nn.utils.clip_grad_norm_` and `Optimizer.step` cost more in their own bookkeeping (grouping
the tensors by device and dtype, profiler hooks, walking the state per parameter) than in the
arithmetic. These do the same operations in the same order on the same tensors, so the
weights, the gradients and Adam's moments come out equal to the bit; what they skip is what a
single CPU parameter group with plain Adam never needs.
"""

import torch
from torch.optim.adam import adam
from torch import Tensor


@torch.no_grad()
def clip_grad_norm(grads: list[Tensor], max_norm: float) -> None:
    """g <- g * min(max_norm / (||g||_2 + 1e-6), 1) with ||g||_2 the norm of all of `grads` as one vector:
    `torch.nn.utils.clip_grad_norm_(..., foreach=True)`'s arithmetic, in place."""
    total = torch.linalg.vector_norm(torch.stack(torch._foreach_norm(grads, 2.0)), 2.0)
    torch._foreach_mul_(grads, torch.clamp(max_norm / (total + 1e-6), max=1.0))


@torch.no_grad()
def adam_step(optimizer: torch.optim.Adam) -> None:
    """`optimizer.step()` for a fused Adam of one parameter group: the functional `torch.optim.adam.adam`
    on the group's tensors and moments. The first step, which creates the moments, is the optimizer's own."""
    (group,) = optimizer.param_groups
    params = [p for p in group["params"] if p.grad is not None]
    states = [optimizer.state.get(p) for p in params]
    if not all(states) or group["amsgrad"] or not group["fused"]:
        optimizer.step()
        return
    beta1, beta2 = group["betas"]
    adam(
        params, [p.grad for p in params], [s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states], [],
        [s["step"] for s in states], fused=True, amsgrad=False, beta1=beta1, beta2=beta2, lr=group["lr"],
        weight_decay=group["weight_decay"], eps=group["eps"], maximize=group["maximize"],
        decoupled_weight_decay=group["decoupled_weight_decay"],
    )
