"""The update's clip and Adam step give, to the bit, what torch's clip_grad_norm_ and Adam.step give."""

import copy

import pytest
import torch
from torch import nn

from heural.rl.descent import adam_step, clip_grad_norm


def net_and_adam():
    torch.manual_seed(0)
    net = nn.Sequential(nn.Linear(6, 16), nn.ReLU(), nn.Linear(16, 1))
    return net, torch.optim.Adam(net.parameters(), lr=3e-4, eps=1e-5, fused=True)


@pytest.mark.parametrize("max_norm", [0.5, 1e6])
def test_clip_and_step_are_torchs_to_the_bit(max_norm):
    ours, theirs = net_and_adam(), net_and_adam()
    for step in range(5):
        x = torch.randn(32, 6) * (step + 1)
        for (net, opt), mine in ((ours, True), (theirs, False)):
            for p in net.parameters():
                p.grad = None
            (net(x) ** 2).mean().backward()
            params = list(net.parameters())
            if mine:
                clip_grad_norm([p.grad for p in params], max_norm)
                adam_step(opt)
            else:
                nn.utils.clip_grad_norm_(params, max_norm, foreach=True)
                opt.step()
        if step == 2:
            # Moments loaded from a checkpoint are new tensors: the step reads them afresh.
            state = copy.deepcopy(theirs[1].state_dict())
            ours[1].load_state_dict(copy.deepcopy(state))
    for a, b in zip(ours[0].parameters(), theirs[0].parameters()):
        assert torch.equal(a, b)
    for a, b in zip(ours[1].state.values(), theirs[1].state.values()):
        assert all(torch.equal(a[key], b[key]) for key in ("step", "exp_avg", "exp_avg_sq"))
    assert not torch.equal(next(ours[0].parameters()), next(net_and_adam()[0].parameters()))
