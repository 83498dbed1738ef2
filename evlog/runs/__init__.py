"""Reading runs back: their metadata and frames, and the frames a command chooses.

The read side of what :mod:`evlog.output` writes, shared by ``replay``, ``export``
and ``check``. See docs/architecture.md.
"""
