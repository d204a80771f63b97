"""Rigid-Body-Spring Network mechanics with fracture (PHYSICS.md §3).

Not built yet: the RBSN component arrives with the lattice issue. Until then the
registry offers ``mechanics.model: none`` only.
"""
