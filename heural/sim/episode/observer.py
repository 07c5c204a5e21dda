"""What an episode tells whoever watches it: the recorder, a checker in the tests.

The simulator writes what happens to the episode's event log (heural.sim.episode.events), and the
log hands an `Observer` the events at every advance, as one block of rows: an observer such
as the MCAP recorder works on many events at once, and the simulator calls nobody per event.
`Observer` does nothing here. Observers watch and never change the episode: they are not
part of its state, and a fork starts unwatched, with a log that writes nothing.
"""


class Observer:
    """What an observer is told, each a no-op here; `heural.record.Recorder` writes it to MCAP."""

    def reset(self, wh) -> None:
        """Watching `wh` starts at its step `wh.t`: an episode starts, or a fork is watched."""

    def advance(self, wh, events, until: int) -> None:
        """The episode moves on to step `until`: every step before it is final. `events`
        (heural.sim.episode.events.Events) holds what was logged since the last advance, all at step `wh.t`,
        in order; its arrays are the log's, valid during the call only."""

    def finish(self, wh) -> None:
        """The last task was delivered at step `wh.t` (and the steps up to it advanced); `wh.summary()` holds the figures."""


NULL = Observer()
