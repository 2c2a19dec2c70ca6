"""`navloop simulate` runs an SSP that is not NavLoop's: two small C FMUs of our own (a
bouncing ball and a Van der Pol oscillator forced by the ball's height, tests/data/toy_fmus,
from the textbook equations; Reference-FMUs' own binaries are not used, see toy_ssp.py),
checked against independent solutions with scipy's solve_ivp."""
import numpy as np
import pandas as pd
import pytest
import toy_ssp
from scipy.integrate import solve_ivp

pytestmark = pytest.mark.slow

G, E_BOUND, MU_BOUND = 9.81, toy_ssp.BINDINGS["BouncingBall"]["e"], toy_ssp.BINDINGS["VanDerPol"]["mu"]


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return toy_ssp.build_ssp(tmp_path_factory.mktemp("toy"))


def ball_reference(times: np.ndarray) -> np.ndarray:
    """h(t) by solve_ivp with an impact event restarting at v -> -e v (no closed form used)."""
    def hit(t, y):
        return y[0]
    hit.terminal, hit.direction = True, -1
    out = np.empty_like(times)
    t0, y0 = 0.0, [1.0, 0.0]
    done = 0
    while done < len(times):
        sol = solve_ivp(lambda t, y: [y[1], -G], (t0, times[-1] + 1.0), y0, events=hit, dense_output=True,
                        rtol=1e-12, atol=1e-14, method="DOP853")
        t_end = sol.t_events[0][0] if sol.t_events[0].size else np.inf
        while done < len(times) and times[done] <= t_end:
            out[done] = sol.sol(times[done])[0]
            done += 1
        t0, y0 = t_end, [0.0, -E_BOUND * sol.y_events[0][0][1]]
    return out


def vdp_reference(times: np.ndarray, u_held: np.ndarray) -> np.ndarray:
    """x(t) by solve_ivp, interval by interval, with the forcing u_held[k] on (t_k, t_k+1]."""
    x = np.empty_like(times)
    y = np.array([2.0, 0.0])
    x[0] = y[0]
    for k in range(len(times) - 1):
        u = u_held[k]
        sol = solve_ivp(lambda t, s: [s[1], MU_BOUND * (1 - s[0] ** 2) * s[1] - s[0] + u], (times[k], times[k + 1]),
                        y, rtol=1e-12, atol=1e-14, method="DOP853")
        y = sol.y[:, -1]
        x[k + 1] = y[0]
    return x


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_simulate_runs_a_third_party_style_ssp_like_the_independent_solution(ssp, tmp_path, algorithm, capsys):
    from navloop.cli import main

    assert main(["simulate", str(ssp), "--stop", "3", "--step", "0.01", "--algorithm", algorithm,
                 "--out", str(tmp_path), "--json"]) == 0
    frame = pd.read_csv(tmp_path / "timeseries.csv", index_col=0)
    times = frame.index.to_numpy()
    assert len(times) == 301 and times[-1] == pytest.approx(3.0)
    h_ref = ball_reference(times)
    # the ball bounced (the bound e = 0.8 was applied, not the FMU's start 0.7): its 3rd impact is at 1.99 s
    assert (np.diff(np.sign(np.diff(frame["BouncingBall.h_m"]))) > 0).sum() >= 3
    ball_err = np.abs(frame["BouncingBall.h_m"].to_numpy() - h_ref).max()
    # the forcing each Van der Pol step sees: the ball's height at the step's end (Gauss-Seidel,
    # ball first) or at its start (Jacobi), held over the step
    u_held = h_ref[1:] if algorithm == "gauss-seidel" else h_ref[:-1]
    x_err = np.abs(frame["VanDerPol.x"].to_numpy() - vdp_reference(times, u_held)).max()
    print(f"{algorithm}: ball {ball_err:.3g} m, Van der Pol {x_err:.3g}")
    # measured (both algorithms): ball 1.8e-14 m (exact parabolas in the FMU, events to ~1e-14
    # in solve_ivp); Van der Pol 2.1e-13 (RK4 at 1 ms sub-steps against DOP853 at rtol 1e-12)
    assert ball_err < 5e-14
    assert x_err < 6e-13


def test_simulate_without_stop_or_step_says_what_is_missing(tmp_path, capsys):
    """An SSD without a DefaultExperiment: one line naming the file, exit 2."""
    import zipfile

    from navloop.cli import main

    src = toy_ssp.build_ssp(tmp_path / "src")
    bare = tmp_path / "bare.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bare, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == "SystemStructure.ssd":
                text = data.decode()
                data = (text[:text.index("<ssd:DefaultExperiment")] + "</ssd:SystemStructureDescription>\n").encode()
            zout.writestr(info.filename, data)
    assert main(["simulate", str(bare)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "SystemStructure.ssd" in err[0] and "--stop" in err[0]
    assert main(["simulate", str(bare), "--stop", "1"]) == 2
    assert "--step" in capsys.readouterr().err
    assert main(["simulate", str(bare), "--stop", "1", "--step", "0.01", "--json"]) == 0
