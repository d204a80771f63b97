"""Mechanics components (docs/theory.md §3): the Rigid-Body-Spring Network with
saw-tooth fracture (``mechanics.model: rbsn``, :mod:`lattice.rbsn` and its parts) and
the continuum check (``mechanics.model: continuum``, :mod:`lattice.continuum`).
"""
