"""What a screenshot of the Rerun viewer shows of an episode: where the floor is, and how much of it is robot.

heural.replay draws the floor as a thin outline in OBSTACLE_COLOR and every robot as a disc
(and its id) in the colour of its state of charge on SOC_CMAP. So the floor view is found as
the largest box whose four sides are long lines of the outline's colour (a time cursor or a
plot's line is one side at most), and a pixel inside it is a robot's when its chromaticity
(its colour divided by its brightest channel, which the viewer's shading of a disc leaves
nearly as it is) lies on SOC_CMAP's and on no other colour the floor view draws: the tasks' orange, the
origins' brown and the legs' colours come close to the map's reds and yellows, and are not
robots. A robot is then a disc of such pixels, which no line is.
"""

from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import to_rgb
from scipy import ndimage

from heural.replay import (DESTINATION_COLOR, DOCK_COLOR, LEG_COLORS, OBSTACLE_COLOR, ORIGIN_COLOR, SOC_CMAP,
                           TASK_COLORS, TRAIL_COLOR)

# How far (0..1, per channel) an anti-aliased or blended pixel of the outline may be from OBSTACLE_COLOR.
OUTLINE_TOLERANCE = 0.08
# The shortest side, in pixels, of a floor view worth looking for: a smaller box is a button's frame.
MIN_SIDE = 150
# A side of the box is a line: this share of its pixels has the outline's colour. On the sorting
# centre the destinations stand on the right edge, every third cell, and hide an eighth of it;
# robots queueing there hide more.
SIDE_SHARE = 0.6
# ... in each of this many equal parts of it: the floor's side and the time panel's dark bar below it
# are no side together.
PARTS = 4
# How far (per channel of the chromaticity) a pixel may be from a colour and still be drawn in it.
CHROMA_TOLERANCE = 0.06
# A robot's pixel is no shadow and no near-white: the viewer's background and labels' boxes are grey.
MIN_BRIGHTNESS = 0.25
MIN_SATURATION = 0.2
# A robot's disc is at least this many pixels across, where the legs and the arrows are less: a disc of
# 0.45 cells is 8 pixels across in the check's floor view of a 64 x 64 map (some 670 pixels square),
# 6 on a map of 100 cells, about as large a map as the check can judge; a leg is 2 pixels wide, an
# arrow 3 at most, and the blends where they cross less.
CORE = 3
# ... and it keeps this many pixels at least once its rim is taken off (CORE), where the tip of an
# orange arrow under a label's grey box keeps one: the robots' discs measured here keep 8 to 32.
CORE_PIXELS = 4


@dataclass(frozen=True)
class Box:
    """The floor's outline in the image: rows top..bottom and columns left..right, the outline included."""

    top: int
    bottom: int
    left: int
    right: int

    def inside(self, image: np.ndarray) -> np.ndarray:
        """The pixels strictly inside the outline."""
        return image[self.top + 1:self.bottom, self.left + 1:self.right]


def rgb(image: np.ndarray) -> np.ndarray:
    """An image as floats 0..1 without alpha (matplotlib.image.imread gives PNG's RGBA so)."""
    image = np.asarray(image)
    if image.dtype == np.uint8:
        image = image / 255.0
    return image[..., :3]


def _lines(cumulative: np.ndarray, start: int, stop: int) -> np.ndarray:
    """Whether each line across a cumulative count of outline pixels (along axis 0) is a side from start
    to stop, inclusive: SIDE_SHARE of each of its PARTS in the outline's colour."""
    cuts = np.linspace(start, stop + 1, PARTS + 1).round().astype(int)
    counts = cumulative[cuts[1:]] - cumulative[cuts[:-1]]
    return (counts >= SIDE_SHARE * np.diff(cuts)[:, None]).all(axis=0)


def floor_box(image: np.ndarray) -> Box | None:
    """The floor's outline: the largest box, at least MIN_SIDE a side, whose four sides are lines of the
    outline's colour (docks, stations and robots on the outline hide some of it), or None.

    Every pair of rows long enough in that colour is tried as top and bottom; between them, every
    pair of columns that are sides, widest first, as left and right, until the top and the bottom
    are sides between those too (a plot's time cursor beside the floor is a line of its height too).
    """
    outline = (np.abs(rgb(image) - np.array(to_rgb(OBSTACLE_COLOR))) <= OUTLINE_TOLERANCE).all(axis=-1)
    by_column = np.vstack([np.zeros((1, outline.shape[1]), np.int64), np.cumsum(outline, axis=0)])
    by_row = np.vstack([np.zeros((1, outline.shape[0]), np.int64), np.cumsum(outline.T, axis=0)])
    rows = np.flatnonzero(outline.sum(axis=1) >= MIN_SIDE)
    best, area = None, 0
    for i, top in enumerate(rows):
        for bottom in rows[i + 1:]:
            if bottom - top < MIN_SIDE:
                continue
            sides = np.flatnonzero(_lines(by_column, top, bottom))
            pairs = sorted(((a, b) for a in sides for b in sides if b - a >= MIN_SIDE), key=lambda p: p[0] - p[1])
            for left, right in pairs:
                if (bottom - top) * (right - left) <= area:
                    break
                if _lines(by_row[:, [top, bottom]], left, right).all():
                    best, area = Box(int(top), int(bottom), int(left), int(right)), (bottom - top) * (right - left)
                    break
    return best


def _chromaticity(colors: np.ndarray) -> np.ndarray:
    return colors / np.maximum(colors.max(axis=-1, keepdims=True), 1e-9)


def _near(colors: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """For each chromaticity in `colors`, whether one of `palette` is within CHROMA_TOLERANCE in every channel."""
    return (np.abs(colors[:, None, :] - palette[None, :, :]).max(axis=-1) <= CHROMA_TOLERANCE).any(axis=1)


# SOC_CMAP from 0 % to 100 %, finely enough that no robot's colour falls between two samples.
ROBOT_CHROMAS = _chromaticity(colormaps[SOC_CMAP](np.linspace(0.0, 1.0, 512))[:, :3])
# Everything else the floor view draws in colour (heural.replay).
OTHER_CHROMAS = _chromaticity(np.array([to_rgb(c) for c in (*TASK_COLORS.values(), *LEG_COLORS.values(), DOCK_COLOR,
                                                             ORIGIN_COLOR, DESTINATION_COLOR, TRAIL_COLOR)]))


def robot_mask(pixels: np.ndarray) -> np.ndarray:
    """Which of the pixels (..., 3 floats 0..1) are drawn in a robot's colour, judged once per distinct colour."""
    pixels = rgb(pixels)
    codes = np.round(pixels * 255).astype(np.int64) @ np.array([1 << 16, 1 << 8, 1])
    distinct, index = np.unique(codes.ravel(), return_inverse=True)
    colors = np.stack([distinct >> 16, (distinct >> 8) & 255, distinct & 255], axis=-1) / 255.0
    brightest, faintest = colors.max(axis=-1), colors.min(axis=-1)
    saturation = 1 - faintest / np.maximum(brightest, 1e-9)
    chroma = _chromaticity(colors)
    robot = ((brightest >= MIN_BRIGHTNESS) & (saturation >= MIN_SATURATION) & _near(chroma, ROBOT_CHROMAS)
             & ~_near(chroma, OTHER_CHROMAS))
    return robot[index].reshape(codes.shape)


def robot_discs(mask: np.ndarray) -> int:
    """How many robots' discs a mask of robot-coloured pixels holds: its parts that are CORE pixels
    across in every direction over CORE_PIXELS of them, as a disc of a few pixels' radius is and a
    line, an arrow or a letter is not (where the tasks' grey arrows cross the legs' orange, or a
    label's box lies over an arrow, the blend can take the colour of a robot's)."""
    parts, count = ndimage.label(ndimage.binary_erosion(mask, np.ones((CORE, CORE), bool)))
    return int((np.bincount(parts.ravel(), minlength=count + 1)[1:] >= CORE_PIXELS).sum())


@dataclass(frozen=True)
class FloorView:
    """What a screenshot shows: the floor's outline (None when it shows no floor), its robot-coloured
    pixels, and the robots' discs among them."""

    box: Box | None
    robot_pixels: int
    robots: int

    @property
    def robots_seen(self) -> bool:
        return self.box is not None and self.robots > 0


def look(image: np.ndarray) -> FloorView:
    """Find the floor in a screenshot, and the robots' colour and discs inside it."""
    image = rgb(image)
    box = floor_box(image)
    if box is None:
        return FloorView(None, 0, 0)
    mask = robot_mask(box.inside(image))
    return FloorView(box, int(mask.sum()), robot_discs(mask))
