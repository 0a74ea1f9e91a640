"""The estimation layer: the filter core (censored update, prediction, fading), compiled, and
the EKF and UKF estimators built on filterpy's filters.
"""

__all__ = ["core", "ekf", "ukf"]
