"""The package's version (its own module, so that modules can read it without importing the
package's ``__init__``)."""

__version__ = "0.1.0"
