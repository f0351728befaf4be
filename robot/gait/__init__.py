"""Gaits of the robot as pure-numpy pattern generators, importable without DART."""
