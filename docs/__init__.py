"""The documentation site (Sphinx + MyST); a package only so that its conftest.py has a name of its own."""
