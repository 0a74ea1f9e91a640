"""The loop layer: controllers, actuators and sensors as loop parts, the laws as the compiled
loops run them, the model-predictive laws' programs, a law's reconfiguration after a tether
cut or about a periodic reference, and the sampled-data loops (compiled kernels and their Python
drivers).
"""

__all__ = ["actuators", "continuous", "controller", "controllers", "ekf_kernel", "ekf_runner",
           "law_kernel", "linear_kernel", "linear_runner", "mpc", "output", "python_loop",
           "reconfigure", "records", "reference", "sensors", "ukf_kernel"]
