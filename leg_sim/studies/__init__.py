"""Studies: orchestration of template computations into result files and figures."""
