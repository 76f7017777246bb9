"""WingStudio: edit, analyse and fly URDF aircraft with Drake-style force elements."""

__version__ = "0.1.0"
