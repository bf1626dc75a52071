"""The version of symkin (one place; ``symkin.__version__``)."""
__version__ = "0.1.0"
