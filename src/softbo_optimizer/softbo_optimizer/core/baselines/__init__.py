"""The six baselines of section VI.B, with the same ask/tell interface as the proposed method.

Every constant the paper does not give is a documented default option of its class.
"""

from .ba import BAOptimizer
from .gridsearch import GS1Optimizer, GS10Optimizer
from .pso import PSOOptimizer
from .sha import SHAOptimizer
from .ssa import SSAOptimizer

__all__ = [
    'BAOptimizer',
    'GS1Optimizer',
    'GS10Optimizer',
    'PSOOptimizer',
    'SHAOptimizer',
    'SSAOptimizer',
]
