"""The loop layer: controllers, actuators and sensors as loop parts, and the sampled-data loops
(compiled kernels and their Python drivers).
"""

__all__ = ['actuators', 'controllers', 'ekf_kernel', 'ekf_runner', 'linear_kernel', 'sampled', 'sensors']
