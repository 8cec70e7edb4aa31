"""Physical constants, defined once."""

G = 9.80665  # [m/s²] standard gravity, ISO 80000-3
