"""The application layer: the command-line interface and the HTML report.
"""

__all__ = ["cli", "report"]
