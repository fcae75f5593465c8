# Executables (wiring + main) come here: svoc-sim (offline simulator), later svoc-rt.
