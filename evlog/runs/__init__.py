"""Reading runs back: their metadata and frames, and the frames a command chooses.

The read side, shared by ``replay``, ``export`` and ``check``: docs/architecture.md#layout.
"""
