#!/usr/bin/python3
"""One sphere's oblique impact on a flat plane, or on a free sphere at rest, in LAMMPS (fix wall/gran with pair
granular's hooke + linear_history law, damping velocity, the scene's parameters:
k_n = 1e4, e_n as given, k_t = 2/7 k_n, tangential dashpot ct_fraction c_n, dt = t_c/50),
the outside reference for the friction test "oblique impacts against LAMMPS"
(tests/engine/test_friction.cpp, which runs the same impacts through vibroshear's law).

  /usr/bin/python3 tools/lammps/oblique_impact.py [--spheres] [v_t v_n mu_p e_n ct_fraction ...]

Prints one line per impact: the sphere's v_x, v_z and spin w_y after 0.2 time units
(d = rho_p = 1, the sphere starting at z = 0.51 above the plane z = 0). With --spheres
the partner is a second sphere at rest at the origin (pair granular, m_eff = m/2 in
c_n), the incoming one starting at (b, 0, 1.01), b the sixth number of each case."""
import math
import os
import subprocess
import sys
import tempfile

SPHERE_CASES = [(0.5, -1.0, 0.5, 0.9, 0.5, 0.3), (1.0, -1.0, 0.5, 0.9, 0.5, 0.0)]
CASES = [(0.5, -1.0, 0.5, 0.9, 0.5), (1.0, -1.0, 0.5, 0.9, 0.5), (0.2, -1.0, 0.5, 0.9, 0.5), (2.0, -1.0, 0.1, 0.9, 0.5)]


def impact(vt, vn, mu, e, ct_fraction, b=None):
    m, k = math.pi / 6.0, 1e4
    meff = m if b is None else m / 2.0  # against a plane, or a free sphere
    ln_e = math.log(e)
    c = 2.0 * (-ln_e / math.sqrt(math.pi ** 2 + ln_e ** 2)) * math.sqrt(k * meff)
    dt = math.pi / math.sqrt(k / meff - (c / (2.0 * meff)) ** 2) / 50.0
    law = f"hooke {k} {c} tangential linear_history {2.0 / 7.0 * k} {ct_fraction} {mu} damping velocity"
    if b is None:
        setup = f"""boundary p p f
region box block -50 50 -50 50 -1 5
create_box 1 box
create_atoms 1 single 0 0 0.51
set atom 1 diameter 1.0 density 1.0
velocity all set {vt} 0 {vn}
pair_style zero 1.0
pair_coeff * *
fix w all wall/gran granular {law} zplane 0.0 NULL"""
    else:
        setup = f"""boundary f f f
region box block -20 20 -20 20 -20 20
create_box 1 box
create_atoms 1 single {b} 0 1.01
create_atoms 1 single 0 0 0
set atom * diameter 1.0 density 1.0
group incoming id 1
velocity incoming set {vt} 0 {vn}
pair_style granular
pair_coeff * * {law}
neighbor 0.3 bin"""
    with tempfile.TemporaryDirectory() as d:
        open(os.path.join(d, "in.impact"), "w").write(f"""units lj
atom_style sphere
atom_modify map array
{setup}
comm_modify vel yes
fix i all nve/sphere
timestep {dt}
run {round(0.2 / dt)}
write_dump all custom out.dump id vx vz omegay modify format float %.10f
""")
        r = subprocess.run(["lmp", "-in", "in.impact", "-screen", "none", "-log", "log.impact"], cwd=d,
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"oblique_impact.py: lmp failed ({r.returncode}): {r.stderr.strip() or r.stdout[-400:]}")
        rows = [l.split() for l in open(os.path.join(d, "out.dump")).read().split("\n") if l.strip()]
        first = [r for r in rows if r[0] == "1" and len(r) == 4][-1]  # the incoming sphere (atom 1)
    return float(first[1]), float(first[2]), float(first[3])


if __name__ == "__main__":
    args = sys.argv[1:]
    spheres = "--spheres" in args
    args = [a for a in args if a != "--spheres"]
    n = 6 if spheres else 5
    if len(args) % n:
        sys.exit(f"usage: oblique_impact.py [--spheres] [v_t v_n mu_p e_n ct_fraction{' b' if spheres else ''} ...] (groups of {n} numbers)")
    try:
        cases = [tuple(map(float, args[i:i + n])) for i in range(0, len(args), n)] or (SPHERE_CASES if spheres else CASES)
    except ValueError as err:
        sys.exit(f"oblique_impact.py: not a number: {err}")
    for case in cases:
        vx, vz, wy = impact(*case)
        names = "v_t %g v_n %g mu_p %g e_n %g ct_fraction %g" + (" b %g" if spheres else "")
        print((names + ": v_x %.6f v_z %.6f w_y %.6f") % (*case, vx, vz, wy))
