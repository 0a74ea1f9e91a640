"""The loop layer: controllers, actuators and sensors as loop parts, and the sampled-data loops
(compiled kernels and their Python drivers).
"""

__all__ = ["actuators", "continuous", "controller", "controllers", "ekf_kernel", "ekf_runner",
           "linear_kernel", "linear_runner", "output", "python_loop", "records", "sensors",
           "ukf_kernel"]
