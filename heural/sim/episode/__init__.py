"""The running episode: the event loop (`Warehouse`) over the parts that each own a piece of its state."""
