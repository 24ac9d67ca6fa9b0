"""Studies on the model: workspace maps (Fig. 8), reductions and the fast path (Table 3), design sweeps,
and the paper's tables side by side with ours."""
