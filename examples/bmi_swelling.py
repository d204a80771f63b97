"""The swelling case coupled through BMI calls only: flow and lattice adapters, the
fields passed by name each coupling step, the final vertical stress at probe P1.

    .venv/bin/python examples/bmi_swelling.py cases/swelling.yaml
"""
import sys

import numpy as np
import yaml

from coupler.bmi import FlowBmi, MechanicsBmi

case = sys.argv[1] if len(sys.argv) > 1 else "cases/swelling.yaml"
flow, mech = FlowBmi(), MechanicsBmi()
flow.initialize(case)
mech.initialize(case)
shared = [n for n in flow.get_output_var_names() if n in mech.get_input_var_names()]


def pass_fields():
    for name in shared:
        mech.set_value(name, flow.get_value(name, np.empty(flow.get_var_nbytes(name) // 8)))


pass_fields()                                  # the state at t = 0, fixed as such by
stress = mech.get_value("stress", np.empty(mech.get_var_nbytes("stress") // 8))  # a read
while flow.get_current_time() < flow.get_end_time():
    flow.update()
    pass_fields()
    mech.update()
n = mech.get_grid_node_count(0)
xyz = np.column_stack([getattr(mech, f"get_grid_{a}")(0, np.empty(n)) for a in "xyz"])
p1 = np.asarray(yaml.safe_load(open(case))["probes"]["P1"], dtype=float)
node = int(np.argmin(np.linalg.norm(xyz - p1, axis=1)))
mech.get_value("stress", stress)
print(f"stress_zz at P1: {stress.reshape(n, 3, 3)[node, 2, 2]:.12e} Pa")
flow.finalize()
mech.finalize()
