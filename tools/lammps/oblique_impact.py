#!/usr/bin/python3
"""One sphere's oblique impact on a flat plane in LAMMPS (fix wall/gran with pair
granular's hooke + linear_history law, damping velocity, the scene's parameters:
k_n = 1e4, e_n as given, k_t = 2/7 k_n, tangential dashpot ct_fraction c_n, dt = t_c/50),
the outside reference for the friction test "oblique impacts against LAMMPS"
(tests/engine/test_friction.cpp, which runs the same impacts through vibroshear's law).

  /usr/bin/python3 tools/lammps/oblique_impact.py [v_t v_n mu_p e_n ct_fraction ...]

Prints one line per impact: the sphere's v_x, v_z and spin w_y after 0.2 time units
(d = rho_p = 1, the sphere starting at z = 0.51 above the plane z = 0)."""
import math
import os
import subprocess
import sys
import tempfile

CASES = [(0.5, -1.0, 0.5, 0.9, 0.5), (1.0, -1.0, 0.5, 0.9, 0.5), (0.2, -1.0, 0.5, 0.9, 0.5), (2.0, -1.0, 0.1, 0.9, 0.5)]


def impact(vt, vn, mu, e, ct_fraction):
    m, k = math.pi / 6.0, 1e4
    ln_e = math.log(e)
    c = 2.0 * (-ln_e / math.sqrt(math.pi ** 2 + ln_e ** 2)) * math.sqrt(k * m)  # m_eff = m against a plane
    dt = math.pi / math.sqrt(k / m - (c / (2.0 * m)) ** 2) / 50.0
    with tempfile.TemporaryDirectory() as d:
        open(os.path.join(d, "in.impact"), "w").write(f"""units lj
atom_style sphere
atom_modify map array
boundary p p f
region box block -50 50 -50 50 -1 5
create_box 1 box
create_atoms 1 single 0 0 0.51
set atom 1 diameter 1.0 density 1.0
velocity all set {vt} 0 {vn}
pair_style zero 1.0
pair_coeff * *
comm_modify vel yes
fix w all wall/gran granular hooke {k} {c} tangential linear_history {2.0 / 7.0 * k} {ct_fraction} {mu} damping velocity zplane 0.0 NULL
fix i all nve/sphere
timestep {dt}
run {round(0.2 / dt)}
write_dump all custom out.dump id vx vz omegay modify format float %.10f
""")
        r = subprocess.run(["lmp", "-in", "in.impact", "-screen", "none", "-log", "log.impact"], cwd=d,
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"oblique_impact.py: lmp failed ({r.returncode}): {r.stderr.strip() or r.stdout[-400:]}")
        last = open(os.path.join(d, "out.dump")).read().split("\n")[-2].split()
    return float(last[1]), float(last[2]), float(last[3])


if __name__ == "__main__":
    args = sys.argv[1:]
    if len(args) % 5:
        sys.exit("usage: oblique_impact.py [v_t v_n mu_p e_n ct_fraction ...] (groups of five numbers)")
    try:
        cases = [tuple(map(float, args[i:i + 5])) for i in range(0, len(args), 5)] or CASES
    except ValueError as err:
        sys.exit(f"oblique_impact.py: not a number: {err}")
    for case in cases:
        vx, vz, wy = impact(*case)
        print("v_t %g v_n %g mu_p %g e_n %g ct_fraction %g: v_x %.6f v_z %.6f w_y %.6f" % (*case, vx, vz, wy))
