"""The anthropometric index finger: Buchholz lengths, cylinder masses and inertias, checked against the
closed forms they come from and against the engine's mass matrix of the straight finger."""
import math

import numpy as np
import pytest

import finger_lq as fl


def test_lengths_are_buchholz_ratios_of_hand_length():
    p = fl.anthropometric_index_finger(0.2)
    # 0.2 * ratio: one multiplication, exact to an ulp
    np.testing.assert_allclose(p.lengths, [0.049, 0.0286, 0.0194], rtol=1e-15)
    np.testing.assert_allclose(p.com_offsets, np.asarray(p.lengths) / 2, rtol=1e-15)


def test_masses_and_inertias_are_those_of_solid_cylinders():
    d = np.array([0.02, 0.018, 0.016])
    p = fl.anthropometric_index_finger(0.19, d)
    l = np.asarray(p.lengths)
    m_expected = 1160.0 * math.pi * (d / 2) ** 2 * l
    np.testing.assert_allclose(p.masses, m_expected, rtol=1e-14)  # the same formula, other rounding order
    # A 19 cm hand: 17, 8 and 4 g, the figures the module docstring gives.
    np.testing.assert_allclose(p.masses, [0.0170, 0.0080, 0.0043], atol=5e-5)
    np.testing.assert_allclose(p.inertias, m_expected * (3 * (d / 2) ** 2 + l**2) / 12, rtol=1e-14)


def test_straight_finger_mass_matrix_is_the_parallel_axis_sum():
    """At theta = 0 the finger is a straight line: M[0, 0] = sum_i I_i + m_i c_i^2 with c_i the distance of
    link i's centre of mass from the MCP joint (parallel-axis theorem), an independent closed form of what
    the engine builds from the Jacobians of the centres of mass. Round-off only: 1e-13 relative."""
    p = fl.anthropometric_index_finger(0.185)
    l, m, I = (np.asarray(v) for v in (p.lengths, p.masses, p.inertias))
    c = np.cumsum(l) - l / 2
    M = fl.Chain(p).mass_matrix(np.zeros(3))
    assert M[0, 0] == pytest.approx(float(np.sum(I + m * c**2)), rel=1e-13)
    c2 = c[1:] - l[0]
    assert M[1, 1] == pytest.approx(float(np.sum(I[1:] + m[1:] * c2**2)), rel=1e-13)
    assert M[2, 2] == pytest.approx(float(I[2] + m[2] * (l[2] / 2) ** 2), rel=1e-13)


def test_the_preset_runs_the_tapping_task_to_finite_results():
    """The paper's task with this finger runs to a status with finite outputs. It does not succeed with the
    paper's weights (the contact phase diverges for this light finger: see the README's presets section),
    so success is not asserted; the engine's contract (finite, flagged, no crash) is."""
    c = fl.TaskConfig.paper()
    c.chain = fl.anthropometric_index_finger(0.19)
    c.project_theta0 = True  # the paper's theta0 is on x = 0 for the paper's lengths, not for these
    c.free_max_iterations = 30
    r = fl.run_task(c)
    assert r.summary["simulation"]["status"] == "ok"
    assert np.all(np.isfinite(r.series))
    assert r.summary["contact_design"]["theta0_phi_m"] == pytest.approx(0.0, abs=1e-12)  # projected onto x = 0


@pytest.mark.parametrize("kwargs, field", [({"hand_length_m": -0.1}, "hand_length_m"),
                                           ({"hand_length_m": float("nan")}, "hand_length_m"),
                                           ({"diameters_m": [0.02, 0.02]}, "diameters_m"),
                                           ({"diameters_m": [0.02, 0.0, 0.01]}, "diameters_m"),
                                           ({"density_kg_m3": 0}, "density_kg_m3")])
def test_bad_arguments_name_the_argument(kwargs, field):
    with pytest.raises(ValueError, match=field):
        fl.anthropometric_index_finger(**kwargs)


def test_the_preset_completes_the_papers_task_with_the_shipped_defaults():
    """Issue 15's must-show for this finger: with the shipped defaults (TaskConfig.defaults(): the finger-scaled
    weights, the exact ZOH contact design and the torque weighted about u0) and the surface moved through its
    fingertip at theta0, the paper's task ends with lambda within 1e-3 N of lambda_ref and every joint within
    0.01 deg of theta0, never pulling (the thresholds test_task.cpp holds the paper's finger to;
    cpp/tests/test_fingers.cpp runs this finger, rebuilt from the same formulas, with the scaled ones). With the
    paper's contact design (apps/paper.yaml's euler and zero) it does not: the tap is flagged."""
    c = fl.TaskConfig.defaults()
    assert c.contact_discretisation == fl.Discretisation.zoh
    assert c.contact_torque_reference == fl.TorqueReference.equilibrium
    c.chain = fl.anthropometric_index_finger(0.19)
    c.surface_offset = float(fl.Chain(c.chain).fingertip(np.asarray(c.theta0_deg) * np.pi / 180)[0])
    r = fl.run_task(c)
    sim = r.summary["simulation"]
    assert abs(sim["final_lambda_N"] - 0.1) < 1e-3
    assert sim["final_posture_error_deg"] < 0.01
    assert sim["pulling_samples"] == 0
    assert r.summary["contact_design"]["loop_stable"]
    assert r.summary["design_weights"]["scaling"] == "finger_scaled"
    assert r.ok
    c.contact_discretisation = fl.Discretisation.euler
    c.contact_torque_reference = fl.TorqueReference.zero
    paper_design = fl.run_task(c)
    assert not paper_design.ok and not paper_design.summary["outcome"]["succeeded"]
