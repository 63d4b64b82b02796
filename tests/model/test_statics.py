"""Static stance torques: equilibrium in Pinocchio, and less sag under them in MuJoCo."""

import numpy as np
import pinocchio as pin

from calfarm_kin import sim
from calfarm_kin.model import stance_statics


def test_forces_carry_the_weight_and_torques_balance(robot, q_stand):
    st = stance_statics(robot, q_stand)
    weight = robot.total_mass_kg() * 9.81
    assert np.isclose(st.foot_forces_n[:, 2].sum(), weight, rtol=1e-9)
    assert np.all(st.foot_forces_n[:, 2] > 0) and st.base_residual < 1e-9
    # independent check: Pinocchio's RNEA at rest with the foot forces as external wrenches
    # applied at the floor contact points gives zero on the base and tau on the joints
    pin.framesForwardKinematics(robot.model, robot.data, q_stand)
    fext = pin.StdVec_Force()
    for _ in range(robot.model.njoints):
        fext.append(pin.Force.Zero())
    for k, leg in enumerate(("FL", "FR", "RL", "RR")):
        frame = robot.model.frames[robot.frame_id(f"{leg}_foot")]
        p = robot.data.oMf[robot.frame_id(f"{leg}_foot")].translation.copy()
        p[2] = 0.0
        f = st.foot_forces_n[k]
        world = pin.Force(f, np.cross(p, f))
        fext[frame.parentJoint] += robot.data.oMi[frame.parentJoint].actInv(world)
    zero = np.zeros(robot.model.nv)
    tau = pin.rnea(robot.model, robot.data, q_stand, zero, zero, fext)
    assert np.allclose(tau[:6], 0.0, atol=1e-9)
    assert np.allclose(tau[6:], st.tau[6:], atol=1e-9)


def test_feedforward_removes_the_stance_sag_in_mujoco(robot, q_stand):
    sag = {}
    for ff in (False, True):
        rep = sim.hold_configuration(robot, q_stand, 1.0, feedforward=ff, lift_m=0.005)
        assert rep.all_feet_in_contact
        sag[ff] = q_stand[2] - rep.final_q[2]
    assert sag[False] > 0.008 and abs(sag[True]) < 0.003
