"""The dog study simulated offline: `power` runs many whole studies at once for `coachlab power`."""
