"""Tests of isostatic.experiments, in memory (a package: its basenames repeat those of tests/library
and tests/plotting, which pytest's default import mode cannot tell apart otherwise)."""
