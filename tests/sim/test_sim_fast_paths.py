"""The per-tick reads of a control loop (measured q, contacts, the stance monitor) equal their
straightforward numpy forms exactly, and bad values still get a CalfarmError naming them."""

import math

import numpy as np
import pytest

from calfarm_kin import sim
from calfarm_kin.errors import CalfarmError
from calfarm_kin.sim.conventions import wxyz_to_xyzw


def _q_oracle(s):
    """Pinocchio q from MuJoCo qpos joint by joint (names), quaternion normalised by norm."""
    robot = s.robot
    qpos = s.data.qpos
    q = np.zeros(robot.model.nq)
    q[0:3] = qpos[0:3]
    q[3:7] = wxyz_to_xyzw(qpos[3:7])
    for name in robot.model.names[2:]:
        j = robot.model.joints[robot.model.getJointId(name)]
        if j.nq == 1:
            q[j.idx_q] = s.data.joint(name).qpos[0]
    q[3:7] /= np.linalg.norm(q[3:7])
    return q


def _contacts_oracle(s):
    """(feet touching, other body-name pairs) from the contact arrays, vectorised."""
    m, d = s.model, s.data
    n = d.ncon
    touching = np.zeros(4, dtype=bool)
    b1, b2 = m.geom_bodyid[d.contact.geom1[:n]], m.geom_bodyid[d.contact.geom2[:n]]
    feet = list(s.foot_bodies)
    others = []
    for a, b in zip(b1.tolist(), b2.tolist(), strict=True):
        if b == 0 and a in feet:
            touching[feet.index(a)] = True
        elif a == 0 and b in feet:
            touching[feet.index(b)] = True
        else:
            others.append((m.body(a).name, m.body(b).name))
    return touching, others


@pytest.fixture(scope="module")
def falling(robot):
    """A simulator without the mesh excludes (links touch each other at rest), standing on four
    feet; the test then tucks a leg so the stance tips over."""
    spec = sim.build_spec(robot)
    for e in list(spec.excludes):
        spec.delete(e)
    s = sim.Simulator(robot, spec.compile())
    s.place(robot.standing_configuration())
    return s


def test_measured_q_contacts_and_monitor_equal_their_numpy_forms(robot, falling):
    s = falling
    s.data.qpos[3:7] *= 1.001  # a quaternion that needs the normalisation
    mon = sim.StanceMonitor(s)
    ref_base, ref_feet = s.base_position(), s.foot_positions()
    drift = slip = 0.0
    counts = np.zeros(4)
    seen_other = seen_lifted = False
    q_bad = robot.standing_configuration()
    q_bad[robot.idx_q("FL_calf_joint")] = -2.4
    for k in range(300):
        if k == 100:
            s.command(q_bad)
        s.step(2)
        assert np.array_equal(s.q(), _q_oracle(s))
        touching, others = s.contacts()
        want_touching, want_others = _contacts_oracle(s)
        assert touching.dtype == bool and np.array_equal(touching, want_touching)
        assert others == want_others
        seen_other |= bool(others)
        seen_lifted |= not touching.all()
        mon.sample()
        counts += want_touching
        drift = max(drift, float(np.linalg.norm(s.base_position() - ref_base)))
        step_slip = np.linalg.norm((s.foot_positions() - ref_feet)[:, :2], axis=1)
        slip = max(slip, float(step_slip.max()))
        assert (mon.base_drift, mon.foot_slip) == (drift, slip)
    assert seen_other and seen_lifted  # both branches of the contact sort were exercised
    assert np.array_equal(mon.contact_counts, counts) and mon.samples == 300
    assert counts.min() >= 100  # every foot down in the quiet stance


def test_fast_checks_still_name_bad_values(robot, falling):
    conv = falling.conv
    qpos = falling.data.qpos.copy()
    for bad in (np.nan, np.inf):
        qpos[9] = bad
        with pytest.raises(CalfarmError, match="qpos must be finite"):
            conv.qpos_to_q(qpos)
        q = robot.standing_configuration()
        q[20] = bad
        with pytest.raises(CalfarmError, match="q must be finite"):
            conv.q_to_ctrl(q)
        with pytest.raises(CalfarmError, match="finite"):
            robot.check_q(q)
    huge = robot.standing_configuration()
    huge[20] = 1e200  # finite, though its dot product overflows: still valid input
    with np.errstate(over="ignore"):
        assert robot.check_q(huge) is huge and conv.q_to_ctrl(huge).max() == 1e200
    with pytest.raises(CalfarmError, match=r"shape \(27,\)"):
        robot.check_q(huge[:-1])
    assert math.isfinite(conv.qpos_to_q(falling.data.qpos).sum())
