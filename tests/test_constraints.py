

def test_derive_prints_the_closure_in_freudensteins_form_and_the_reduced_model(fourbar, capsys):
    import sympy as sp

    from symkin.constraints.printing import _null_space
    rc, out, err = run(capsys, "derive", "fourbar", "--loops", "--quiet")
    assert rc == 0
    for text in ("K_1 cos θ_4 − K_2 cos θ_2 + K_3 = cos(θ_2 - θ_4)", "K_3 = (a² - b² + c² + d²)/(2 a c)",
                 "Δ = b c s_3", "Δ² M_r", "τ_a = Sᵀ Jᵀ F", "Φ_q ="):
        assert text in out, text
    # the printed S and M_r are the numeric ones
    det, N = _null_space(fourbar, numeric=True)
    rng = np.random.default_rng(SEED + 7)
    q, _ = _state(fourbar, rng)
    subs = dict(zip(fourbar.q, q))
    S = np.array(N.subs(subs).evalf(), dtype=float) / float(det.subs(subs))
    np.testing.assert_allclose(S, fourbar.numeric("null_space")(q), atol=1e-12)
    M = np.array(fourbar.mass_matrix(numeric=True).subs(subs).evalf(), dtype=float)
    np.testing.assert_allclose(S.T @ M @ S, fourbar.numeric("M_reduced")(q), atol=1e-12)


def test_ignore_constraints_is_stated_in_derives_header(capsys):
    rc, out, err = run(capsys, "derive", "fourbar", "--fk", "--quiet", "--ignore-constraints")
    assert rc == 0 and "--ignore-constraints: the constraints loop are left out; this is the open tree" in out
