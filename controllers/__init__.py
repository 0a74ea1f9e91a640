"""Shipped controller and estimator designs (TOML), installed as ``tethercontrol.controllers``."""
