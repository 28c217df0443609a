"""The re-investigating Bayesian optimiser and its six baselines, the evaluation simulator and benchmark, the optimize node, rosbag2 MCAP bag writing, replay, resume and reports."""
