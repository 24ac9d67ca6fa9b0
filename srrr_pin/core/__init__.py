"""The model core: the paper's method.

Parameters (Table 1), the generated URDF, kinematics (Eqs. 1-4), Timoshenko element
kernels (Eqs. 5-13), the independent coordinates (Eqs. 24-43), one generic assembler
(Eq. 44), the effect families, the model/data pair, the eigen seam (Eqs. 45-46) and
the mode shapes along the rods.
"""
