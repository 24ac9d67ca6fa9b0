"""Studies on the model: workspace maps (Fig. 8), reductions and the fast path (Table 3), design sweeps,
the paper's tables side by side with ours, the model's predictions written out (modes, FRFs) and the
calibration and validation runs of a data folder."""
