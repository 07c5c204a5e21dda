"""A checkpoint's episodes under way: a sub-env's state of plain lists and numbers is saved with its
lists of numbers as tensors, and loads back as the very lists and numbers it was."""

import io

import numpy as np
import torch

from heural.rl.rollout import packed, unpacked

STATE = {
    "rng": {"bit_generator": "PCG64", "state": {"state": 2**127 + 5, "inc": 3}, "has_uint32": 0},
    "warehouse": {
        "cells": np.arange(12, dtype=np.int64).reshape(3, 4).tolist(),
        "soc": [99.5, 0.1 + 0.2, float("inf"), -0.0],
        "held": [True, False],
        "none_yet": [],
        "empty_rows": np.zeros((2, 0), dtype=np.int32).tolist(),
        "t": 17,
        "names": ["open64", "a"],
        "ragged": [[1, 2], [3]],
        "huge": [2**64 - 1, 1],
        "mixed": [1, 2.5],
        "flags": [True, 2],
        "parts": [{"ids": [4, 5]}, {"ids": []}],
    },
}


def test_lists_of_numbers_are_saved_as_tensors_and_load_back_as_they_were():
    saved = packed(STATE)
    wh = saved["warehouse"]
    assert isinstance(wh["cells"], torch.Tensor) and wh["cells"].dtype == torch.int64 and wh["cells"].shape == (3, 4)
    assert wh["soc"].dtype == torch.float64 and wh["held"].dtype == torch.bool
    assert isinstance(wh["parts"][0]["ids"], torch.Tensor)
    # Lists that are no block of numbers stay lists, item by item.
    assert wh["names"] == ["open64", "a"] and wh["huge"] == [2**64 - 1, 1]
    assert wh["mixed"] == [1, 2.5] and wh["flags"] == [True, 2]
    assert [type(x) for x in wh["ragged"]] == [torch.Tensor, torch.Tensor]
    buffer = io.BytesIO()
    torch.save(saved, buffer)
    buffer.seek(0)
    back = unpacked(torch.load(buffer, weights_only=True))
    assert repr(back) == repr(STATE)
    assert [type(x) for x in back["warehouse"]["cells"][0]] == [int] * 4
    assert str(back["warehouse"]["soc"][3]) == "-0.0"


def test_a_state_saved_before_packing_loads_unchanged():
    assert repr(unpacked(STATE)) == repr(STATE)
