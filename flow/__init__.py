"""Flow components on the shared grid (docs/theory.md §2): prescribed fields
(``flow.model: prescribed``), Richards flow (``richards``) and TOUGH-style two-phase
water–air flow (``two-phase``), on the finite-volume machinery of :mod:`flow.fv`."""
