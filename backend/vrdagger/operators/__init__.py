"""Synthetic operators: scripted experts per task and a parametric human hand that emits WebXR keypoints."""
