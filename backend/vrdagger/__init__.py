"""vrdagger: immersive VR teleoperation and uncertainty-guided on-policy correction for dexterous hands."""

__version__ = "0.1.0"
