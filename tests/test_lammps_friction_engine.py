"""granstudy's frictional dynamics against LAMMPS's gran/hertz/history (issue 18, item 6).

Three cases, each run from the same state in both codes at a fixed step, in chunks
of M steps; after every chunk the positions (x at the minimum image), velocities,
spins, total forces and torques are compared:

1. a disk on the bottom pushed sideways by a force staircase, rotation frozen or free
   (stick, then slip at mu m g; rolling, then slip above 3.5 mu m g);
2. two spinning disks in an oblique collision, no gravity, no bottom;
3. a pile of 50 disks settling from granstudy's gas under gravity.

gamma_n = 0 in all (LAMMPS multiplies the normal damping by sqrt(R_eff delta),
granstudy does not).  The pushed disk and the collision run twice: without
tangential damping, comparing every quantity, and with gamma_t = GAMMA_T in both
codes (the engine's Friction record takes it directly), comparing the trajectory
(positions, velocities, spins): granstudy's side reads the forces of a chunk's last
state from its static contact list, which leaves the damping out.  Together they
test the tangential history, its projection, the tangential damping, the Coulomb
rescaling and the rotations.

Each case runs against two implementations of the agreed law
(issue 18, item 1): ``reference``, the plain numpy statement of it in
:mod:`friction_reference` (which checks this harness and the law itself against
LAMMPS today), and ``engine``, granstudy's kernels
(:func:`granstudy.engine.friction_dynamics.run_frictional_dynamics`), skipped until
that module exists.  granstudy's side reads its forces and torques after a chunk
from :func:`granstudy.engine.friction_contacts.frictional_contact_list` on a copy of
the history: with no damping the static contact forces of the chunk's last state
are the forces of its last step (the same overlaps and histories, capped alike).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import friction_reference as ref
from granstudy import lammps
from granstudy import lammps_friction as lf
from granstudy.gas import initial_state
from granstudy.params import Bottom, Material, Protocol, Scenario

pytestmark = pytest.mark.skipif(
    lammps.lmp_executable() is None,
    reason="LAMMPS (lmp) is not on the PATH: apt-get install lammps",
)

K = Material().stiffness
K_BOTTOM = Bottom().stiffness_ratio * K
MU = 0.5
RATIO = 2.0 / 7.0
#: Tangential damping (1 / sqrt(d/g)): with a = sqrt(R_eff delta) ~ 0.02 d it damps the
#: tangential oscillations in a few of their periods.
GAMMA_T = 500.0
QUANTITIES = ("pos", "vel", "omega", "force", "torque")


@dataclass(frozen=True)
class Case:
    """One state and run, as both codes take it (masses as LAMMPS rounds them)."""

    pos: np.ndarray
    vel: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    width: float
    g: float
    rotation: bool
    dt: float
    chunk_steps: int
    chunks: int
    push: lf.Push | None = None
    #: the tangential damping gamma_t of pairs and bottom (1 / sqrt(d/g))
    gamma_t: float = 0.0

    @property
    def compared(self) -> tuple[str, ...]:
        """The quantities compared: the forces only without damping (module doc)."""
        return QUANTITIES if self.gamma_t == 0.0 else ("pos", "vel", "omega")

    @property
    def mass(self) -> np.ndarray:
        return lf.lammps_mass(self.radius)

    @property
    def inertia(self) -> np.ndarray:
        if not self.rotation:
            return np.full(len(self.radius), np.inf)
        return 0.4 * self.mass * self.radius**2

    def push_at(self, chunk: int) -> np.ndarray:
        """granstudy's push (N, 2) during chunk ``chunk``."""
        push = np.zeros((len(self.radius), 2))
        if self.push is not None:
            push[self.push.index] = self.push.levels[min(chunk, len(self.push.levels) - 1)]
        return push


def lammps_trajectory(case: Case, workdir: Path, perturbation: float = 0.0) -> lf.Trajectory:
    """LAMMPS's run of ``case``; ``perturbation``: every coordinate moved by +-that much."""
    pos = case.pos.copy()
    if perturbation:
        signs = np.random.default_rng(20261218).choice([-1.0, 1.0], pos.shape)
        pos += perturbation * signs
    workdir.mkdir(parents=True, exist_ok=True)
    height = float(case.pos[:, 1].max() + 10.0)
    lammps.write_data(
        workdir / "state.data", pos, case.vel, case.radius, case.width, height, omega=case.omega
    )
    law = lf.FrictionalLaw(
        K,
        K_BOTTOM,
        MU,
        MU,
        tangential_stiffness_ratio=RATIO,
        gamma_t=case.gamma_t,
        bottom_gamma_t=case.gamma_t,
    )
    run = lf.TrajectoryRun(
        law, case.dt, case.chunk_steps, case.chunks, case.rotation, case.g, case.push
    )
    lammps.run(lf.trajectory_input("state.data", run), workdir)
    return lf.read_trajectory(workdir / "traj.dump", len(case.radius))


def _frame(pos, vel, omega, force, torque) -> dict:
    return {
        "pos": np.array(pos),
        "vel": np.array(vel),
        "omega": np.array(omega),
        "force": np.array(force),
        "torque": np.array(torque),
    }


def _stack(frames: list[dict]) -> lf.Trajectory:
    get = {q: np.array([f[q] for f in frames]) for q in QUANTITIES}
    steps = np.arange(len(frames), dtype=np.int64)
    return lf.Trajectory(steps, wall_force=np.zeros_like(get["pos"]), **get)


def reference_trajectory(case: Case) -> lf.Trajectory:
    """The plain statement of the law (:mod:`friction_reference`), chunk by chunk."""
    state = ref.State(
        case.pos.copy(),
        case.vel.copy(),
        case.omega.copy(),
        case.radius,
        case.mass,
        case.inertia,
        case.width,
        case.g,
    )
    law = ref.Law(K, K_BOTTOM, MU, MU, RATIO, gamma_t=case.gamma_t, bottom_gamma_t=case.gamma_t)
    force, torque = ref.forces(state, law, case.push_at(0), case.dt, update=False)
    frames = [_frame(state.pos, state.vel, state.omega, force, torque)]
    for chunk in range(case.chunks):
        force, torque = ref.run_chunk(state, law, case.push_at(chunk), case.dt, case.chunk_steps)
        frames.append(_frame(state.pos, state.vel, state.omega, force, torque))
    return _stack(frames)


def _record(records, kind, **fields):
    """A kernel record through ``records.make`` where it knows the kind."""
    return records.make(kind, **fields) if kind in records.FIELDS else kind(**fields)


def _engine_frame(engine, grains, spins, box, law, friction, history, push) -> dict:
    """State, net force and torque after a chunk, from the static contact list."""
    spare = type(history)(*(np.array(part, copy=True) for part in history))
    c = engine["friction_contacts"].frictional_contact_list(grains, box, law, friction, spare)
    bal = lf.frictional_balance(
        c.a, c.b, c.fx, c.fz, c.fn, c.ft, grains.radius, grains.mass, MU, MU, g=box.g
    )
    return _frame(grains.pos, grains.vel, spins.omega, bal.force + push, bal.torque)


def engine_trajectory(case: Case, engine: dict) -> lf.Trajectory:
    """granstudy's kernels on ``case``, one call of run_frictional_dynamics per chunk."""
    from granstudy.packing import fixed_step_rules

    records, hertz = engine["records"], engine["hertz"]
    n = len(case.radius)
    grains = records.make(
        records.Grains, pos=case.pos.copy(), vel=case.vel.copy(), radius=case.radius, mass=case.mass
    )
    spins = _record(
        records, records.Spins, angle=np.zeros(n), omega=case.omega.copy(), inertia=case.inertia
    )
    arcs = np.zeros((0, records.N_ARC_COLUMNS))
    box = records.make(records.Box, width=case.width, g=case.g, arcs=arcs, bottom_top=0.0)
    law = records.make(
        records.Law, stiffness=K, gamma=0.0, bottom_stiffness=K_BOTTOM, bottom_gamma=0.0
    )
    friction = _record(
        records,
        records.Friction,
        mu=MU,
        bottom_mu=MU,
        stiffness_ratio=RATIO,
        damping=case.gamma_t,
        bottom_damping=case.gamma_t,
    )
    history = records.empty_history(n, hertz.bottom_pieces(arcs))
    protocol = Protocol()
    step_rule, stop = fixed_step_rules(protocol, case.dt, case.chunk_steps)
    args = (grains, spins, box, law, friction, history)
    frames = [_engine_frame(engine, *args, case.push_at(0))]
    for chunk in range(case.chunks):
        push = case.push_at(chunk)
        result = engine["friction_dynamics"].run_frictional_dynamics(
            *args, push, protocol.skin, step_rule, stop
        )
        assert result.steps == case.chunk_steps, result
        frames.append(_engine_frame(engine, *args, push))
    return _stack(frames)


@pytest.fixture(scope="module")
def engine():
    """granstudy's frictional kernels; the engine tests skip until they are merged."""
    modules = {
        name: pytest.importorskip(f"granstudy.engine.{name}")
        for name in ("friction_dynamics", "friction_contacts", "records", "hertz")
    }
    return modules


def run_ours(implementation: str, case: Case, request) -> lf.Trajectory:
    if implementation == "reference":
        return reference_trajectory(case)
    return engine_trajectory(case, request.getfixturevalue("engine"))


def differences(
    ours: lf.Trajectory, theirs: lf.Trajectory, width: float, compared=QUANTITIES
) -> dict:
    """Per chunk, the largest difference of each quantity over the particles.

    Positions in d (x at the minimum image); the others relative to the largest
    magnitude LAMMPS reached for that quantity over the run (0 where both are 0).
    """
    assert len(ours.step) == len(theirs.step)
    dpos = ours.pos - theirs.pos
    dpos[..., 0] = lf.minimum_image(dpos[..., 0], width)
    out = {"pos": np.max(np.hypot(dpos[..., 0], dpos[..., 1]), axis=1)}
    for q in compared[1:]:
        a, b = getattr(ours, q), getattr(theirs, q)
        diff = np.abs(a - b).reshape(len(a), -1).max(axis=1)
        scale = float(np.max(np.abs(b)))
        out[q] = diff / scale if scale > 0 else diff
    return out


def _digits(x: np.ndarray) -> str:
    worst = float(np.max(x))
    return f"{worst:.1e} ({-math.log10(worst):.1f} digits)" if worst > 0 else "0 (bitwise)"


def assert_agree(diffs: dict, tolerance, what: str) -> None:
    """Every chunk within ``tolerance`` (a number, or per quantity an array per chunk)."""
    for q, d in diffs.items():
        tol = tolerance[q] if isinstance(tolerance, dict) else tolerance
        bad = np.flatnonzero(d > tol)
        assert len(bad) == 0, (
            f"{what}: {q} differs by {d[bad[0]]:.2e} > {np.broadcast_to(tol, d.shape)[bad[0]]:.2e} "
            f"at chunk {bad[0]}; worst over the run {_digits(d)}"
        )


# -- the pushed disk ----------------------------------------------------------------------


def pushed_disk(rotation: bool, gamma_t: float = 0.0) -> Case:
    """A disk (r = 0.5, m = 1) at rest at its static overlap, pushed by a staircase.

    Frozen: 0.4 and 0.8 mu m g (stick: the undamped tangential spring oscillates),
    then 1.2 and 1.6 (slide).  Free: 0.5 and 1.5 (rolling, < 3.5 mu m g), then 2.0
    and 2.5 (slip).  Each level for 4 chunks of 250 steps at dt = 5e-4.
    """
    radius = np.array([0.5])
    mass = float(lf.lammps_mass(radius)[0])
    overlap = (mass / (K_BOTTOM * math.sqrt(0.5))) ** (2.0 / 3.0)
    factors = [0.5, 1.5, 2.0, 2.5] if rotation else [0.4 * MU, 0.8 * MU, 1.2 * MU, 1.6 * MU]
    levels = np.repeat(np.array([[f * mass, 0.0] for f in factors]), 4, axis=0)
    return Case(
        pos=np.array([[4.0, 0.5 - overlap]]),
        vel=np.zeros((1, 2)),
        omega=np.zeros(1),
        radius=radius,
        width=8.0,
        g=1.0,
        rotation=rotation,
        dt=5e-4,
        chunk_steps=250,
        chunks=len(levels),
        push=lf.Push(np.array([0]), levels),
        gamma_t=gamma_t,
    )


@pytest.mark.parametrize("implementation", ["reference", "engine"])
@pytest.mark.parametrize("gamma_t", [0.0, GAMMA_T], ids=["elastic", "damped"])
@pytest.mark.parametrize("rotation", [False, True], ids=["frozen", "free"])
def test_pushed_disk_agrees(implementation, rotation, gamma_t, tmp_path, request):
    """A single disk is not chaotic: every quantity agrees to 1e-10 relative (positions
    1e-12 d) over the whole staircase, through stick, slip and their transitions."""
    case = pushed_disk(rotation, gamma_t)
    theirs = lammps_trajectory(case, tmp_path)
    ours = run_ours(implementation, case, request)
    diffs = differences(ours, theirs, case.width, case.compared)
    tolerance = {q: 1e-10 for q in QUANTITIES} | {"pos": 1e-12}
    assert_agree(diffs, tolerance, f"pushed disk ({implementation})")


# -- two disks in an oblique collision ----------------------------------------------------


def oblique_collision(gamma_t: float = 0.0) -> Case:
    """Radii 0.5 and 0.6, approach at 1 sqrt(g d) 40 degrees off the line of centres.

    Spins 8.5 and -4: the contact (about 0.05 long, 460 steps) slides for its first
    steps, sticks, and slides again through its last 45 steps as it unloads.  No
    gravity, far above the bottom; dt = 1e-4, 30 chunks of 50 steps.
    """
    radius = np.array([0.5, 0.6])
    reach, angle = float(radius.sum()), math.radians(40.0)
    pos = np.array(
        [[2.0, 5.0], [2.0 + reach * math.cos(angle) + 0.02, 5.0 + reach * math.sin(angle)]]
    )
    return Case(
        pos=pos,
        vel=np.array([[1.0, 0.0], [0.0, 0.0]]),
        omega=np.array([8.5, -4.0]),
        radius=radius,
        width=8.0,
        g=0.0,
        rotation=True,
        dt=1e-4,
        chunk_steps=50,
        chunks=30,
        gamma_t=gamma_t,
    )


@pytest.mark.parametrize("implementation", ["reference", "engine"])
@pytest.mark.parametrize("gamma_t", [0.0, GAMMA_T], ids=["elastic", "damped"])
def test_oblique_collision_agrees(implementation, gamma_t, tmp_path, request):
    """Two disks, one smooth collision: every quantity to 1e-10 relative, positions 1e-12 d."""
    case = oblique_collision(gamma_t)
    theirs = lammps_trajectory(case, tmp_path)
    ours = run_ours(implementation, case, request)
    diffs = differences(ours, theirs, case.width, case.compared)
    tolerance = {q: 1e-10 for q in QUANTITIES} | {"pos": 1e-12}
    assert_agree(diffs, tolerance, f"oblique collision ({implementation})")


# -- a settling pile ----------------------------------------------------------------------

#: How much more than LAMMPS's own divergence from a 1e-15 perturbation the two codes
#: may differ by (see test_pile_agrees).
DIVERGENCE_FACTOR = 1e3
#: The smallest tolerance (relative; d for positions): the rounding that a few thousand
#: steps of two different summation orders accumulate before any chaos amplifies it.
ROUNDING_FLOOR = 1e-11


def settling_pile() -> Case:
    """granstudy's gas of 50 disks (seed 1, W = 8), 20 chunks of 250 steps at dt = 5e-4.

    The gas falls freely until t = 0.6, the lowest disks reach the bottom at t = 0.75
    and by t = 2.5 (the end) every disk has collided many times.
    """
    scenario = Scenario("friction_pile", n_particles=50, width=8.0)
    gas = initial_state(scenario, 1)
    return Case(
        pos=gas.pos,
        vel=gas.vel,
        omega=np.zeros(scenario.n_particles),
        radius=gas.radius,
        width=scenario.width,
        g=1.0,
        rotation=True,
        dt=5e-4,
        chunk_steps=250,
        chunks=20,
    )


@pytest.fixture(scope="module")
def pile_lammps(tmp_path_factory):
    """LAMMPS's pile, and its own divergence from a 1e-15 perturbation of the gas."""
    case = settling_pile()
    work = tmp_path_factory.mktemp("pile")
    theirs = lammps_trajectory(case, work / "same")
    perturbed = lammps_trajectory(case, work / "perturbed", perturbation=1e-15)
    envelope = {
        q: np.maximum.accumulate(d) for q, d in differences(perturbed, theirs, case.width).items()
    }
    return case, theirs, envelope


def test_pile_divergence_is_measured(pile_lammps):
    """The compared time is one in which the pile's chaos has not yet eaten the digits.

    LAMMPS against itself from positions moved by +-1e-15 (measured 2026-12-18, the
    running maximum over the chunks): nothing grows while the gas falls freely; once
    the disks collide (t > 0.75) the difference grows about tenfold per 0.25 time
    units.  Relative to each quantity's largest value (positions in d):

    ========  =======  =======  =======  =======  =======
    t         pos      vel      omega    force    torque
    ========  =======  =======  =======  =======  =======
    1.25      7e-14    3e-13    2e-13    3e-13    8e-14
    2.0       2e-12    1e-11    7e-12    5e-12    1e-11
    2.5       5e-11    5e-10    4e-10    5e-10    2e-10
    3.0       4e-09    3e-08    1e-08    2e-08    2e-08
    ========  =======  =======  =======  =======  =======

    So at the end of the compared run (t = 2.5) floating point leaves 9-10 digits;
    by t = 5 the two runs are different piles (differences of order 1).
    """
    case, theirs, envelope = pile_lammps
    assert theirs.pos[-1, :, 1].min() < 0.5  # disks have reached the bottom
    assert all(float(e[-1]) < 1e-8 for e in envelope.values()), envelope


@pytest.mark.parametrize("implementation", ["reference", "engine"])
def test_pile_agrees(implementation, pile_lammps, request):
    """The pile agrees to the digits that its chaotic divergence leaves.

    A 1e-15 perturbation of LAMMPS's own gas sets the envelope of what floating
    point allows at each chunk (test_pile_divergence_is_measured).  Two codes differ
    in rounding at every step, not once: injections at every step grow into at most
    about 1 / (lambda dt) = 200 times one of them (lambda = 9 per time unit, the
    measured growth, dt = 5e-4), each one 0.1-1 times the 1e-15 kick.  So each
    quantity must agree within 1e3 times LAMMPS's envelope, and never need better
    than 1e-11 (what two summation orders accumulate over the run before chaos
    amplifies it).  The plain numpy statement of the law (``reference``) stayed
    within 3 times the envelope all along (3e-10 of the velocities at t = 2.5).
    The failure message gives the digits that agreed.
    """
    case, theirs, envelope = pile_lammps
    ours = run_ours(implementation, case, request)
    diffs = differences(ours, theirs, case.width)
    tolerance = {q: np.maximum(DIVERGENCE_FACTOR * e, ROUNDING_FLOOR) for q, e in envelope.items()}
    assert_agree(diffs, tolerance, f"pile ({implementation})")


# -- a static frictional packing: the same balance check in both codes -------------------


def test_static_packing_passes_the_same_balance_check():
    """granstudy's static frictional pile passes the check LAMMPS's passes.

    The LAMMPS side: test_lammps_friction.test_static_pile_balances_forces_and_torques
    (50 disks of the same gas, mu = 0.5).  Here the same function,
    :func:`granstudy.lammps_friction.frictional_balance`, takes granstudy's own
    FrictionalContactList: net force and torque (lever arm the radius) of every disk
    below force_tol, |f_t| <= mu f_n to rounding, and the residuals the packing
    reports are the ones its contacts give.
    """
    from granstudy import params
    from granstudy.packing import make_packing

    if not hasattr(params, "Friction"):
        pytest.skip("granstudy.params.Friction is not merged yet")
    scenario = Scenario("friction_pile", n_particles=50, width=8.0, friction=params.Friction(mu=MU))
    p = make_packing(scenario, 1)
    c = p.contacts
    bal = lf.frictional_balance(c.a, c.b, c.fx, c.fz, c.fn, c.ft, p.radius, p.mass, MU, MU)
    tol = scenario.protocol.force_tol
    assert bal.force_residual <= tol
    assert bal.torque_residual <= tol
    assert bal.coulomb_excess <= 1e-12
    assert np.allclose(np.hypot(c.fn, c.ft), np.hypot(c.fx, c.fz), rtol=1e-12, atol=0)
    # residuals of ~1e-10 m g from sums of forces of ~10 m g: rounding ~1e-14, so 1e-12
    assert bal.force_residual == pytest.approx(p.max_residual, rel=1e-3, abs=1e-12)
    assert bal.torque_residual == pytest.approx(p.max_torque_residual, rel=1e-3, abs=1e-12)
