"""Plain-Python core of softbo_optimizer (never imports rclpy).

Modules, one concern each (BoTorch/scikit-learn style):
  domain       the discrete search grid S with units (eq. 28)
  gp           the Gaussian-process model over S (eq. 17-19)
  acquisition  LCB, theta(n), the random delta (eq. 21-24), seeded tie-breaking argmin
  stopping     the termination rules (eq. 25 for the proposed method, repeat rule for BA)
  optimizer    the ask/tell base class shared by every method (state, failures, counts)
  proposed     the paper's method (Fig. 7)
  nbo/         noise-aware BO: features, model (MAP GP), acquisition (KG*), stopping (regret), method
  baselines    GS1, GS10, BA, PSO, SHA, SSA (section VI.B)
  methods      METHODS, make_optimizer(), load_optimizer()
  motion_time  the U path's exact motion time at a setting (known, not learned)
  comparators/ BoTorch (optional)

The benchmark that evaluates these (landscapes, simulator, metrics) is softbo_optimizer.benchmark.
"""
