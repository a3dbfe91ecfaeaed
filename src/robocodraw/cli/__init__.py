"""The ``robocodraw`` command line: one thin module per command over the stage functions."""
