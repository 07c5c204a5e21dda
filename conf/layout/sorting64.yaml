# A 64 x 64 sorting centre (paper Figure 1): 8 conveyor belts (8 x 2 cells, x 2..9) on the left
# whose right-end bins are the task origins, 18 truck bays on the right edge as destinations,
# 9 pallets (4 x 4) in the middle with aisles of 8+ cells, 6 docks along the bottom edge.

name: sorting64
# Moving AI .map file: a name in heural/maps/, else a path relative to the current directory.
map: sorting64.map
# Charging docks as [x, y] (x the column, y the row, origin top-left), along the bottom edge.
docks: [[14, 63], [22, 63], [30, 63], [38, 63], [46, 63], [54, 63]]
# Task origins: the bin cells at the right end of each conveyor belt (two per belt).
origins: [[10, 4], [10, 5], [10, 11], [10, 12], [10, 18], [10, 19], [10, 25], [10, 26],
          [10, 32], [10, 33], [10, 39], [10, 40], [10, 46], [10, 47], [10, 53], [10, 54]]
# Task destinations: the truck bays, one cell each, in the notches of the right wall.
destinations: [[63, 5], [63, 8], [63, 11], [63, 14], [63, 17], [63, 20], [63, 23], [63, 26], [63, 29],
               [63, 32], [63, 35], [63, 38], [63, 41], [63, 44], [63, 47], [63, 50], [63, 53], [63, 56]]
