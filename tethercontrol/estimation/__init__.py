"""The estimation layer: the filter core (censored update, prediction, fading), the update of
tension servos' encoders and the unscented filter's sigma-point arithmetic, compiled, and the
EKF and UKF estimators built on filterpy's filters from their parts: coordinates, prior,
readings' model, update rules, gate, divergence watch and fading, and the faulty sensors'
readings with the watch that leaves a faulty one out; the chi-square quantiles their gates and
bounds use.
"""

__all__ = ["chisquare", "coordinates", "core", "ekf", "encoders", "isolation", "prior", "readings",
           "sigma", "ukf", "updates", "watch"]
