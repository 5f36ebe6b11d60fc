"""Energy balance of a run without damping, friction or earthquake (in-process cores, which the
co-simulation reproduces bit for bit: test_monolithic.py)."""
import re
from pathlib import Path

import numpy as np

from orchestrator.coupling import advance
from orchestrator.monolithic import monolithic_system
from orchestrator.scenario import scenario_from_dict


def test_energy_balance_of_an_undamped_bridge_crossing(repo_root, tmp_path):
    """CRH380A coach with every damper removed, frictionless contact, undamped bridge, straight track:
    E_vehicle + E_bridge changes only by the work fed in at the moving contacts, ∫ f · V ∂d/∂s dt
    (the wheels follow the deflected deck at the held speed V). Measured: the exchange between the
    vehicle and the bridge reaches ~206 J, the fed-in work ~53 J, the balance residual 2.5 J at h = 1 ms
    and 1.3 J at 0.5 ms (first order in h, as the master's moving-rail kinematics and the quadrature of
    the fed-in work are; the closed contacts are held on the moving rails at position level, and that
    correction of the O(h^2)-per-step kinematic drift is what the residual measures)."""
    text = (repo_root / "vehicle_fmu" / "data" / "crh380a.toml").read_text()
    undamped = tmp_path / "undamped.toml"
    undamped.write_text(re.sub(r"^(c[xyz]) = [0-9.e]+", r"\1 = 0.0", text, flags=re.M))
    s = scenario_from_dict({"simulation": {"duration": 0.6}, "vehicle": {"parameter_file": str(undamped)},
                            "track": {"curve_radius": 0.0, "friction_coefficient": 0.0},
                            "bridge": {"position": 10.0, "entry_time": 0.02, "fmu_parameters": {"damping_ratio": 0.0}},
                            "ground_motion": {"source": "none"}})
    system = monolithic_system(s)
    vehicle, bridge = system.vehicle.sim, system.bridge.model
    assert np.abs(vehicle.model.C + vehicle.model.C.T).max() == 0.0      # only gyroscopic terms left
    K_v = 0.5 * (vehicle.model.K + vehicle.model.K.T)

    def energy():
        q, v = vehicle.state.q, vehicle.state.v
        e_vehicle = 0.5 * v @ vehicle.model.M @ v + 0.5 * q @ K_v @ q - vehicle.model.f_static @ q
        u, w = bridge.state.u, bridge.state.v
        return e_vehicle, 0.5 * w @ bridge.M @ w + 0.5 * u @ bridge.K @ u

    e0 = sum(energy())
    residual, exchange, events = [], [], 0
    for _ in range(600):
        system.begin_coupling_step()
        events += len(advance(system, 1e-3, 1e-4))
        e_vehicle, e_bridge = energy()
        residual.append(e_vehicle + e_bridge - e0 - system.moving_contact_work)
        exchange.append(e_bridge)
    assert events == 0
    assert max(exchange) > 150.0                     # the bridge really took up energy (J)
    assert abs(system.moving_contact_work) > 10.0
    assert np.max(np.abs(residual)) < 0.02 * max(exchange)
