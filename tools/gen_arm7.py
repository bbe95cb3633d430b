import numpy as np
# A 7-joint arm of the LBR / Panda family in Khalil's MDH: bodies as solid cylinders with
# their centres of mass off the axes (so that first moments and products of inertia are all
# non-zero), drive terms of a geared arm.
alpha = [0, -np.pi/2, np.pi/2, np.pi/2, -np.pi/2, -np.pi/2, np.pi/2]
r = [0.0, 0.0, 0.42, 0.0, 0.40, 0.0, 0.0]
mass = [4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3]
com = [(0.002, -0.030, -0.12), (0.001, 0.060, 0.035), (-0.004, 0.030, -0.13), (0.003, -0.060, 0.034),
       (0.001, 0.021, -0.11), (0.002, 0.0006, 0.004), (0.006, 0.002, 0.10)]
dims = [(0.08, 0.30), (0.08, 0.25), (0.07, 0.30), (0.07, 0.25), (0.06, 0.25), (0.06, 0.12), (0.04, 0.06)]  # radius, length
Ia = [0.40, 0.40, 0.18, 0.18, 0.05, 0.05, 0.02]
Fv = [1.2, 1.1, 0.8, 0.8, 0.35, 0.3, 0.25]
Fc = [1.5, 1.4, 1.0, 1.0, 0.45, 0.4, 0.3]
qlim = [2.96, 2.09, 2.96, 2.09, 2.96, 2.09, 3.05]
vlim = [1.48, 1.48, 1.74, 1.31, 2.27, 2.36, 2.36]
names = ["a1", "a2", "a3", "a4", "a5", "a6", "a7"]
print("""# A 7-joint arm of the LBR / Panda family (not a real robot's data): Khalil MDH geometry
# (shoulder, elbow and wrist offsets of 0.42 m and 0.40 m, straight up at q = 0), bodies as
# solid cylinders whose centres of mass sit off the axes (every first moment and product of
# inertia non-zero), rotor inertias and friction of a geared arm. Written by
# tools/gen_arm7.py; used by the defaults corpus (examples/corpus).
name = "arm7"
gravity = [0.0, 0.0, -9.81]
""")
for j in range(7):
    m = mass[j]; c = np.array(com[j]); rad, L = dims[j]
    Ic = np.diag([m*(3*rad**2+L**2)/12, m*(3*rad**2+L**2)/12, m*rad**2/2])
    J = Ic + m*(c@c*np.eye(3) - np.outer(c, c))
    assert np.all(np.linalg.eigvalsh(Ic) > 0)
    print(f"""[[joint]]
name = "{names[j]}"
type = "revolute"
alpha = {alpha[j]!r}
d = 0.0
theta = 0.0
r = {r[j]!r}
[joint.limits]
q_min = {-qlim[j]}
q_max = {qlim[j]}
qd_max = {vlim[j]}
qdd_max = 10.0
[joint.params]
XX = {J[0,0]:.10g}
XY = {J[0,1]:.10g}
XZ = {J[0,2]:.10g}
YY = {J[1,1]:.10g}
YZ = {J[1,2]:.10g}
ZZ = {J[2,2]:.10g}
MX = {m*c[0]:.10g}
MY = {m*c[1]:.10g}
MZ = {m*c[2]:.10g}
M = {m}
Ia = {Ia[j]}
Fv = {Fv[j]}
Fc = {Fc[j]}
""")
