"""Tests of the paper diagrams (diagrams package)."""
