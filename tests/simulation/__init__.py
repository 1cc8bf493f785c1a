"""Tests of the simulation package (the run machinery)."""
