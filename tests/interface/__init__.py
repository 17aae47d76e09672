"""The interfaces: the command line, the Python API and bad input to both."""
