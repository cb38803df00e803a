"""Agreement of the chain's inverse dynamics with an independent implementation: MuJoCo."""

from __future__ import annotations

import numpy as np
import pytest

from rewardlfd.model import Chain, hoap3_table1, human_chain

pytestmark = pytest.mark.slow  # MuJoCo models

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is a test dependency: pip install '.[test]'")

# MuJoCo rejects bodies without rotational inertia; a point mass gets this much (kg·m²), which
# changes torques by at most 1e-10 · |α| — far below the 1e-6 relative tolerance.
POINT_INERTIA = 1e-10


def chain_mjcf(chain: Chain) -> str:
    """The chain as an MJCF model: three hinges about +y, each link's mass at its COM."""
    bodies = ""
    closing = ""
    for i in range(3):
        offset = 0.0 if i == 0 else chain.lengths[i - 1]
        iyy = max(chain.inertias[i], POINT_INERTIA)
        com = chain.com_fractions[i] * chain.lengths[i]
        bodies += (
            f'<body name="link{i + 1}" pos="0 0 {offset!r}">'
            f'<joint name="j{i + 1}" type="hinge" axis="0 1 0" damping="0" armature="0"/>'
            f'<inertial pos="0 0 {com!r}" mass="{chain.masses[i]!r}" '
            f'diaginertia="{iyy!r} {iyy!r} {iyy!r}"/>'
        )
        closing += "</body>"
    return (
        '<mujoco model="chain3">'
        '<compiler angle="radian" inertiafromgeom="false"/>'
        f'<option gravity="0 0 {-chain.gravity!r}" timestep="0.001">'
        '<flag contact="disable"/></option>'
        f"<worldbody>{bodies}{closing}</worldbody>"
        "</mujoco>"
    )


def mujoco_inverse(chain: Chain, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    model = mujoco.MjModel.from_xml_string(chain_mjcf(chain))
    data = mujoco.MjData(model)
    out = np.empty_like(q)
    for k in range(q.shape[0]):
        data.qpos[:] = q[k]
        data.qvel[:] = qd[k]
        data.qacc[:] = qdd[k]
        mujoco.mj_inverse(model, data)
        out[k] = data.qfrc_inverse
    return out


CHAINS = {
    "hoap3_table1": hoap3_table1(),
    "human": human_chain(83.4, (0.46, 0.48, 0.34)),
    "distributed": Chain(
        masses=(1.3, 2.1, 5.7),
        lengths=(0.4, 0.45, 0.5),
        com_fractions=(0.43, 0.55, 0.62),
        inertias=(0.021, 0.043, 0.31),
    ),
}


@pytest.mark.parametrize("name", list(CHAINS))
def test_inverse_dynamics_agrees_with_mujoco(name: str, rng: np.random.Generator) -> None:
    chain = CHAINS[name]
    n = 200
    q = rng.uniform(-1.5, 1.5, size=(n, 3))
    qd = rng.normal(0, 2.0, size=(n, 3))
    qdd = rng.normal(0, 5.0, size=(n, 3))
    ours = chain.inverse_dynamics(q, qd, qdd)
    theirs = mujoco_inverse(chain, q, qd, qdd)
    scale = np.max(np.abs(theirs), axis=1, keepdims=True)
    relative = np.abs(ours - theirs) / scale
    assert relative.max() < 1e-6, f"largest relative deviation {relative.max():.2e}"


def test_mass_matrix_agrees_with_mujoco(rng: np.random.Generator) -> None:
    # H's columns are the torques of unit accelerations less the bias torques (qacc = 0).
    chain = CHAINS["distributed"]
    for q in rng.uniform(-1.5, 1.5, size=(20, 3)):
        qd = rng.normal(0, 1.0, 3)
        states = np.repeat(q[None], 4, axis=0)
        vels = np.repeat(qd[None], 4, axis=0)
        accs = np.vstack([np.zeros(3), np.eye(3)])
        torques = mujoco_inverse(chain, states, vels, accs)
        H_mujoco = (torques[1:] - torques[0]).T
        np.testing.assert_allclose(chain.mass_matrix(q), H_mujoco, rtol=1e-9, atol=1e-12)
