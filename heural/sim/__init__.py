"""The simulator, laid out by what belongs together. It builds on `heural.planning` only.

- `world`: the floor (grid, layout), its distances, and the datasets drawn or read on it;
- `rules`: the battery, equation 1's reward, dispatch (`select_robot`) and the episode's rules;
- `episode`: the event-driven `Warehouse` and the parts each owning a piece of its state
  (tasks, fleet, ledger, look-ahead, schedule, metrics, event log), and the view a policy sees;
- `motion`: the adapters over planning's A* and PIBT that move the robots, with the goal and
  dock queues they share;
- `env`: the Gymnasium environment and the agent's observation;
- `setup`: what every episode of a run shares, built once from the above.
"""
