"""Anchors for docs/performance.md: pinocchio's and MuJoCo's costs on exo's own arm.

    PYTHONPATH=python python benches/python/anchors.py [--calls 20000] [--repeat 7]

* pinocchio (pip package ``pin``): ``pin.aba``, ``pin.rnea``, ``pin.crba`` on
  ``exo.ArmModel().to_urdf()``, timed from Python over seeded configurations. Each figure
  includes pinocchio's Python binding (argument conversion, ≈ 0.3–1 µs per call), so it is an
  upper bound of the native C++ cost; the empty call ``pin.neutral`` is timed too, as the
  overhead to subtract.
* MuJoCo (pip package ``mujoco``): the same URDF compiled by MuJoCo, RK4 integrator at dt = 1 ms,
  no contacts; ``mujoco.rollout.rollout`` runs ``--calls`` steps in C (no Python per step): the
  cost of one RK4 step of the plant alone, without a controller.

Prints the medians over ``--repeat`` runs of the wall and process CPU time per call, µs.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import exo
import numpy as np


def median_us(fn: Callable[[], None], calls: int, repeat: int) -> str:
    """Medians over `repeat` runs of the wall and CPU time per call of `fn` (which makes `calls`
    calls), µs, as text."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append((time.perf_counter() - t0) / calls * 1e6)
        cpu.append((time.process_time() - c0) / calls * 1e6)
    return f"wall {statistics.median(wall):7.3f}  CPU {statistics.median(cpu):7.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    calls, repeat = args.calls, args.repeat
    urdf = exo.ArmModel().to_urdf()
    rng = np.random.default_rng(2026)

    import pinocchio as pin

    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    qs = [rng.uniform(-1.0, 1.0, model.nq) for _ in range(256)]
    vs = [rng.uniform(-1.0, 1.0, model.nv) for _ in range(256)]
    taus = [rng.uniform(-5.0, 5.0, model.nv) for _ in range(256)]

    def loop(f: Callable[[int], object]) -> Callable[[], None]:
        def run() -> None:
            for k in range(calls):
                f(k & 255)

        return run

    print(f"pinocchio {pin.__version__} from Python, µs per call (median of {repeat} × {calls}):")
    results = {
        "pin.neutral (binding overhead)": loop(lambda k: pin.neutral(model)),
        "pin.aba": loop(lambda k: pin.aba(model, data, qs[k], vs[k], taus[k])),
        "pin.rnea": loop(lambda k: pin.rnea(model, data, qs[k], vs[k], taus[k])),
        "pin.crba": loop(lambda k: pin.crba(model, data, qs[k])),
    }
    for name, fn in results.items():
        print(f"  {name:32s} {median_us(fn, calls, repeat)}")

    import mujoco
    from mujoco import rollout

    m = mujoco.MjModel.from_xml_string(urdf)
    m.opt.timestep = 1e-3
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    d = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)
    control = np.zeros((1, calls, m.nu))

    def roll() -> None:
        rollout.rollout(m, d, state0[None, :], control, nstep=calls)

    roll()  # warm-up (allocations, thread pool)
    print(f"MuJoCo {mujoco.__version__}, nq = {m.nq}, RK4 dt = 1 ms, rollout of {calls} steps in C:")
    print(f"  mj_step (RK4), per step          {median_us(roll, calls, repeat)}")


if __name__ == "__main__":
    main()
