"""Rotation and rigid-motion maths shared by the simulator, the retargeting solver and the policy.

rotations   batched numpy API: 6D chart, quaternions, matrices, rotation vectors; scalar `gram_schmidt`
lie         SO(3)/SE(3) exp/log (numba kernels), hat, the SE(3) Jacobians the solver needs
rigid_fit   Kabsch: the rigid transform aligning two point sets
"""
