"""The project: docs, the layering of the package, the report page and the figures."""
