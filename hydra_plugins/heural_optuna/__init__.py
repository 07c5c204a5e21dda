"""heural's Optuna sweeper for Hydra (`hydra/sweeper=optuna`), over current Optuna (docs/search.md).

Hydra finds it as it finds every plugin: it imports the modules of the `hydra_plugins`
namespace package (not those whose name starts with `_`, so Optuna is imported only when a
search runs) and registers the Sweeper subclasses it finds there.
"""
