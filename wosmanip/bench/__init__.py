"""Benchmarks of wosmanip and the plain-numpy reference estimator they compare against."""

from .numpy_reference import ReferenceEstimate, numpy_estimate

__all__ = ["ReferenceEstimate", "numpy_estimate"]
