"""The design room: case files, FE model, reduced plant, active and passive suppression design."""
