# The paper's setting: a 64 x 64 floor with no obstacles, 8 docks on the border, no stations.

name: open64
# Moving AI .map file: a name in heural/maps/, else a path relative to the current directory.
map: open64.map
# Charging docks as [x, y] (x the column, y the row, origin top-left), two per side.
docks: [[0, 16], [0, 47], [63, 16], [63, 47], [16, 0], [47, 0], [16, 63], [47, 63]]
