"""The estimation layer: the filter core (censored update, prediction, fading), compiled, and
the EKF and UKF estimators built on filterpy's filters from their parts: coordinates, prior,
readings' model, update rules, gate, divergence watch and fading.
"""

__all__ = ["coordinates", "core", "ekf", "prior", "readings", "ukf", "updates", "watch"]
