"""Correlating modes: MAC and subspace MAC, and the pairing of measured with model modes."""
