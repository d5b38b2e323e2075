"""The Python module: compile errors, runs, the law against the C++ law, online
updates against the gradient, a loop in Python on natmo's plant, bad input.

Run by ctest (tests/python.cmake) with PYTHONPATH at the build's module and
NATMO_SOURCE_DIR, NATMO_LAW_PROBE and NATMO_CLI set. Every random draw is
seeded; no test depends on the wall clock.
"""
import json
import os
import subprocess

import numpy as np
import pytest

import natmo

SOURCE_DIR = os.environ.get("NATMO_SOURCE_DIR", os.getcwd())
PANDA_REACH = os.path.join(SOURCE_DIR, "tasks", "panda_reach.natmo")
BALL_TASK = os.path.join(SOURCE_DIR, "tasks", "planar2r_local_minimum.natmo")

# The planar arm to a joint goal, for the loops in Python.
SWING = """use robot planar2r
task swing {
  start q [0, 0]
  goal q [0.8, -0.5] stiffness 900
  damping 120
  gravity compensate
}
"""


def cpp_torque(path, task, q, qd, move=None):
    """The C++ law's torque (natmo_law_probe), optionally after moving an
    object: move = (name, xyz)."""
    args = [os.environ["NATMO_LAW_PROBE"], path, task,
            ",".join(repr(float(x)) for x in q),
            ",".join(repr(float(x)) for x in qd)]
    if move:
        args += [move[0], ",".join(repr(float(x)) for x in move[1])]
    out = subprocess.run(args, check=True, capture_output=True, text=True)
    return np.array([float(line) for line in out.stdout.split()])


def test_a_compile_error_names_its_place():
    text = SWING.replace("  damping 120\n", "  damping 120\n  frobnicate 3\n")
    with pytest.raises(natmo.CompileError) as caught:
        natmo.compile(text, name="swing.natmo")
    diagnostics = caught.value.diagnostics
    assert len(diagnostics) == 1
    file, line, column, message = diagnostics[0]
    assert (file, line, column) == ("swing.natmo", 6, 3)
    assert "unknown statement `frobnicate`" in message
    # The text is natmo check's: place, message, source line and caret.
    assert "swing.natmo:6:3: error:" in str(caught.value)
    assert "^~~~~~~~~~" in str(caught.value)


def test_a_compile_error_in_a_file_names_the_file(tmp_path):
    path = tmp_path / "bad.natmo"
    path.write_text(SWING.replace("stiffness 900", "stiffness -900"))
    with pytest.raises(natmo.CompileError) as caught:
        natmo.compile(path)
    file, line, column, message = caught.value.diagnostics[0]
    assert file == str(path)
    assert line == 4
    assert "positive" in message
    with pytest.raises(natmo.CompileError) as missing:
        natmo.compile(str(tmp_path / "missing.natmo"))
    assert "cannot open" in str(missing.value)
    file, line, column, message = missing.value.diagnostics[0]
    assert file == str(tmp_path / "missing.natmo")
    assert "No such file" in message


def test_a_run_reports_its_status_and_final_error_as_natmo_run_does():
    program = natmo.compile(PANDA_REACH)
    assert program.tasks == ["reach"]
    result = program.run()
    assert result.status == "converged"
    summary = result.summary
    assert summary["status"] == "converged"
    (error,) = [e for e in summary["final_errors"] if e["term"] == "goal_tip"]
    assert error["unit"] == "m" and error["met"]
    assert error["error"] < 1e-3

    # The trajectory: one row per control sample, to the end of the run.
    n = len(result.t)
    assert result.q.shape == (n, 7) and result.tau.shape == (n, 7)
    assert np.all(np.diff(result.t) > 0)
    assert result.t[-1] == pytest.approx(summary["end_time"], abs=1e-9)
    np.testing.assert_allclose(result.q[-1], summary["final_q"], atol=1e-12)
    tip = program.model.tip_pose(result.q[-1])
    assert np.linalg.norm(tip[:3, 3] - [0.5, 0.2, 0.35]) < 1e-3

    # The same run as the command line's, to the last digit.
    cli = subprocess.run([os.environ["NATMO_CLI"], "run", PANDA_REACH, "--json",
                          "--quiet"], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    expected = json.loads(cli.stdout)
    assert expected["status"] == summary["status"]
    assert expected["end_time"] == summary["end_time"]
    assert expected["final_q"] == summary["final_q"]


def test_torque_equals_the_cpp_law():
    rng = np.random.default_rng(5)
    for path, task in [(PANDA_REACH, "reach"), (BALL_TASK, "trapped")]:
        law = natmo.compile(path).law()
        model = law.model
        lower = np.maximum(model.lower_limits, -3.0)
        upper = np.minimum(model.upper_limits, 3.0)
        for _ in range(5):
            q = rng.uniform(lower, upper)
            qd = rng.uniform(-0.5, 0.5, law.dof)
            tau = law.torque(q, qd)
            assert tau.shape == (law.dof,)
            expected = cpp_torque(path, task, q, qd)
            assert np.max(np.abs(tau - expected)) <= 1e-12 * max(
                1.0, np.max(np.abs(expected)))


def test_moving_an_obstacle_changes_the_torque_as_the_gradient_says():
    law = natmo.compile(BALL_TASK).law()
    assert law.objects == ["ball"]
    # The first link passes within the ball's 15 cm influence, and the
    # command stays inside the effort limits (it is not clamped).
    q = np.array([0.1, 0.3])
    qd = np.zeros(2)
    before_tau = law.torque(q, qd)
    before_grad = law.gradient(q)
    ball = law.object_pose("ball")[:3, 3]
    moved = ball + np.array([-0.02, 0.01, 0.0])
    law.set_object_pose("ball", moved)
    np.testing.assert_array_equal(law.object_pose("ball")[:3, 3], moved)
    tau = law.torque(q, qd)
    assert not law.saturated
    grad = law.gradient(q)

    # tau = g - K2 qd - grad phi: at rest the torque moves by minus the
    # gradient's change, and the gradient is that of the moved potential.
    assert np.linalg.norm(grad - before_grad) > 1.0
    np.testing.assert_allclose(tau - before_tau, -(grad - before_grad),
                               rtol=0, atol=1e-12)
    h = 1e-6
    numeric = np.array([(law.potential(q + h * e) - law.potential(q - h * e))
                        / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-8)
    # The C++ law with the ball moved there agrees.
    expected = cpp_torque(BALL_TASK, "trapped", q, qd, ("ball", moved))
    assert np.max(np.abs(tau - expected)) <= 1e-12 * max(
        1.0, np.max(np.abs(expected)))
    # A rotation of a sphere changes nothing; a pose as (xyz, quaternion).
    half_turn = [np.sin(0.5), 0.0, 0.0, np.cos(0.5)]
    law.set_object_pose("ball", list(moved) + half_turn)
    np.testing.assert_allclose(law.torque(q, qd), tau, rtol=0, atol=1e-12)


def test_a_new_goal_acts_as_the_task_written_with_it():
    law = natmo.compile(PANDA_REACH).law()
    assert law.goals == ["goal_tip", "orient_tip"]
    law.set_goal("goal_tip", [0.4, -0.1, 0.5])
    np.testing.assert_array_equal(law.goal("goal_tip"), [0.4, -0.1, 0.5])
    with open(PANDA_REACH) as f:
        text = f.read().replace("[0.5, 0.2, 0.35]", "[0.4, -0.1, 0.5]")
    written = natmo.compile(text).law()
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.8, 0.6])
    qd = np.full(7, 0.05)
    np.testing.assert_allclose(law.torque(q, qd), written.torque(q, qd),
                               rtol=0, atol=1e-12)


def test_a_python_loop_on_natmos_plant_reaches_the_goal():
    program = natmo.compile(SWING)
    law = program.law()
    model = program.model
    q = program.start()
    qd = np.zeros(2)
    dt = 1e-3
    for _ in range(1000):
        tau = law.torque(q, qd)
        q, qd = model.step(q, qd, tau, dt)
    # Stiffness 900 against damping 120 on inertias of 1 to 5 kg m^2: the
    # slowest mode's time constant is about 0.13 s, so after 1 s the error
    # is about 0.5 mrad (the run is deterministic: no margin is needed for
    # noise).
    assert np.linalg.norm(q - [0.8, -0.5]) < 1e-3
    assert np.linalg.norm(qd) < 1e-2


def test_the_plant_step_matches_natmo_run():
    # The same law on the same RK4 plant, with natmo's 1 ms zero-order hold:
    # the Python loop follows the simulator's trajectory.
    program = natmo.compile(SWING)
    result = program.run(duration=0.5, stop_at_convergence=False)
    law = program.law()
    q, qd = program.start(), np.zeros(2)
    for k in range(len(result.t) - 1):
        np.testing.assert_allclose(q, result.q[k], rtol=0, atol=1e-12)
        q, qd = program.model.step(q, qd, law.torque(q, qd), 1e-3)


def test_model_access_checks_a_result():
    model = natmo.compile(PANDA_REACH).model
    assert model.dof == 7 and model.name == "panda"
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.8, 0.6])
    pose = model.tip_pose(q)
    assert pose.shape == (4, 4)
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3),
                               atol=1e-12)
    # The Jacobian's linear rows are the derivative of the tip position.
    jacobian = model.jacobian(q)
    h = 1e-6
    numeric = np.column_stack([
        (model.tip_pose(q + h * e)[:3, 3] - model.tip_pose(q - h * e)[:3, 3])
        / (2 * h) for e in np.eye(7)])
    np.testing.assert_allclose(jacobian[:3], numeric, atol=1e-8)
    # Gravity holds the arm: no acceleration at rest under tau = g(q).
    qdd = model.forward_dynamics(q, np.zeros(7), model.gravity(q))
    np.testing.assert_allclose(qdd, np.zeros(7), atol=1e-9)
    mass = model.mass_matrix(q)
    np.testing.assert_allclose(mass, mass.T, atol=1e-12)


def test_bad_input_raises_a_clear_error():
    law = natmo.compile(BALL_TASK).law()
    with pytest.raises(ValueError, match="q has 3 values, expected 2"):
        law.torque(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="qd is not finite"):
        law.torque(np.zeros(2), [np.nan, 0])
    with pytest.raises(KeyError, match="no scene object 'box'; its objects: ball"):
        law.set_object_pose("box", [0, 0, 0])
    with pytest.raises(ValueError, match="last row"):
        law.set_object_pose("ball", np.zeros((4, 4)))
    with pytest.raises(ValueError, match="norm 1"):
        law.set_object_pose("ball", [0, 0, 0, 0, 0, 0, 2])
    with pytest.raises(ValueError, match="not orthonormal"):
        law.set_object_pose("ball", np.diag([2.0, 1, 1, 1]))
    with pytest.raises(KeyError, match="no goal 'avoid_scene'.*goal_tip"):
        law.set_goal("avoid_scene", [0, 0, 0])
    with pytest.raises(ValueError, match="takes 3 values"):
        law.set_goal("goal_tip", [0, 0])
    with pytest.raises(ValueError, match="not positive definite"):
        law.set_goal("goal_tip", stiffness=-1.0)
    with pytest.raises(ValueError, match="not symmetric"):
        law.set_goal("goal_tip", stiffness=[[1, 2, 0], [0, 1, 0], [0, 0, 1]])

    program = natmo.compile(PANDA_REACH)
    with pytest.raises(KeyError, match="no task 'grasp'; its tasks: reach"):
        program.law("grasp")
    with pytest.raises(TypeError, match="unknown option 'durration'"):
        program.run(durration=1.0)
    with pytest.raises(ValueError, match="control_period"):
        program.run(control_period=1.5e-3)
    with pytest.raises(ValueError, match="integrator"):
        program.run(integrator="leapfrog")
    with pytest.raises(TypeError, match="path .* or the task text"):
        natmo.compile(42)
    with pytest.raises(ValueError, match="rotation"):
        program.law().set_goal("orient_tip", [1, 2, 3])
