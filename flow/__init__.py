"""Flow components on the shared grid: prescribed fields (now), Richards and
TOUGH-style two-phase flow (the flow issue)."""
