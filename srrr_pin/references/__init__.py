"""Independent references: the OpenSeesPy model, MAC against it (Fig. 7), and measured data made from a
truth model (ours or OpenSeesPy's)."""
