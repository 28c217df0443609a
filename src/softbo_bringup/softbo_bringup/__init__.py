"""Bring-up of the softbo graph: driver, camera and optimiser from one parameter file."""
