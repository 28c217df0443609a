"""nbo: noise-aware Bayesian optimisation (features, model, acquisition, stopping, method)."""

from .method import NBOOptimizer

__all__ = ['NBOOptimizer']
