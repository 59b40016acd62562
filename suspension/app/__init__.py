"""The application layer: the command line and its scenario files."""
