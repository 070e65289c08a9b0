"""The Python API's entry points beside the command line's (docs/api.md); the names are
exported by :mod:`railseg` itself."""
