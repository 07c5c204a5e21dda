# Any Moving AI benchmark map, by path: python -m heural.run layout=movingai layout.map=PATH
# Docks are placed automatically (farthest-point on open floor); tasks may use any free cell.

name: movingai
# Moving AI .map file (required on the command line): a name in heural/maps/, else a path.
map: ???
# Charging docks: `auto` spreads n_docks by farthest-point placement on open floor.
docks: auto
# Number of docks placed when docks is auto.
n_docks: 8
# Or one dock per this many robots of the fleet (rounded up), with n_docks=null: the scale
# benchmark's chargers, sized to its fleets (docs/model.md, The battery and the docks).
robots_per_dock: null
