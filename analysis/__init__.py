"""Reads runs/ and builds the paper's tables and figures; never imports heural.rl internals."""
