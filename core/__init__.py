"""CLASP: language-driven robot skill selection and composition."""

__version__ = "0.1.0"
