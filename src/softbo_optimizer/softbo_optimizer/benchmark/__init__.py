"""The evaluation simulator and benchmark (plain Python): landscapes, the generated suite,
simulated experiments, anytime regret and the paper's indicators."""
