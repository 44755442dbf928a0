"""pointloc: pointing-based object localisation and people detection from depth."""
__version__ = "0.1.0"
