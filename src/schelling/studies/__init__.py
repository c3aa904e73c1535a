"""Studies: declared grids of sweeps and the analyses that turn their stored results into tables."""
