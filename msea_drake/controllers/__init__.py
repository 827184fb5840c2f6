"""The controller table (``registry.py``): one ``ControllerSpec`` per controller."""
