"""Ball-track CSV reading and the ballistic fit of a real throw (plain pytest, no Blender)."""

from pathlib import Path

import numpy as np
import pytest

from sim_core.mocap_fit import BallisticFit, fit_ballistic, fit_throw, read_ball_csv, yup_to_zup

DATA = Path(__file__).parent / "data" / "mocap"
BALL_CSV = DATA / "skillmimic_catch_013_ball.csv"
HEADER = "frame,t_s,ball_x_yup,ball_y_yup,ball_z_yup,contact\n"


def test_yup_to_zup_matches_blender_bvh_axes():
    # Blender's BVH import (forward -Z, up Y): Y-up height becomes Z, -Z (towards the viewer) becomes +Y.
    assert np.allclose(yup_to_zup([1.0, 2.0, 3.0]), [1.0, -3.0, 2.0])


def test_skillmimic_track_reads_in_z_up():
    track = read_ball_csv(BALL_CSV)
    assert len(track.times) == len(track.pos) == len(track.contact) > 60
    assert track.fps == pytest.approx(60.0, rel=1e-3)
    assert track.contact_time == pytest.approx(0.667, abs=0.001)
    # the documented contact height 1.25 m is the Z coordinate now
    assert track.pos[track.contact_index, 2] == pytest.approx(1.25, abs=0.01)


def test_skillmimic_throw_fits_within_2cm():
    fit = fit_throw(read_ball_csv(BALL_CSV))
    assert fit.residual_m <= 0.02
    assert fit.fit.n >= 30
    assert fit.contact_time == pytest.approx(0.667, abs=0.001)
    # the fitted path passes the tracked contact point and the free-gravity check is about g
    assert np.linalg.norm(fit.fit.position(fit.contact_time) - fit.contact_point) < 0.05
    assert 9.0 < fit.gravity_check < 10.6
    assert 1.5 < np.linalg.norm(fit.incoming_velocity) < 5.0
    d = fit.to_dict()
    assert d["fit_residual_m"] == pytest.approx(fit.residual_m, abs=1e-4)


def test_fit_recovers_a_synthetic_flight():
    t = np.arange(20) / 60.0
    p0, v0 = np.array([0.0, -5.0, 1.5]), np.array([0.2, 4.0, 3.0])
    pos = p0 + v0 * t[:, None] + 0.5 * np.array([0, 0, -9.81]) * t[:, None] ** 2
    fit = fit_ballistic(t, pos)
    assert isinstance(fit, BallisticFit)
    assert np.allclose(fit.p0, p0) and np.allclose(fit.v0, v0) and fit.rms_m < 1e-9
    assert fit_ballistic(t, pos, fit_gravity=True).gravity == pytest.approx(9.81)


@pytest.mark.parametrize("text, words", [
    ("", "empty"),
    ("frame,t_s,ball_x_yup,ball_y_yup\n0,0,0,0\n", "lacks the column(s) ball_z_yup, contact"),
    (HEADER + "0,0,0,1,0,0\n1,0.1,0,oops,0,0\n", "line 3 has a value that is not a number"),
    (HEADER + "0,0,0,1,0,0\n1,0.1,0,1\n", "line 3 has 4 values"),
    (HEADER + "".join(f"{i},{i / 60},0,1,0,0\n" for i in range(10)), "no sample with contact=1"),
    (HEADER + "".join(f"{i},{i / 60},0,1,0,{int(i > 1)}\n" for i in range(10)), "only 2 samples before"),
    (HEADER + "0,0,0,1,0,0\n1,0,0,1,0,0\n2,0.1,0,1,0,0\n3,.2,0,1,0,0\n4,.3,0,1,0,1\n", "must increase"),
])
def test_malformed_csv_says_what_is_wrong(tmp_path, text, words):
    path = tmp_path / "ball.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match="ball track") as e:
        fit_throw(read_ball_csv(path))
    assert words in str(e.value)


def test_missing_file_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="cannot read ball track"):
        read_ball_csv(tmp_path / "nope.csv")


def flight_csv(tmp_path, t, pos, contact_from: int) -> Path:
    """A ball-track CSV of Z-up positions ``pos`` (N, 3) m at ``t`` (N,) s, contact from sample
    ``contact_from`` on."""
    rows = [HEADER]
    for i, (ti, (x, y, z)) in enumerate(zip(t, pos)):
        rows.append(f"{i},{ti:.5f},{x:.5f},{z:.5f},{-y:.5f},{int(i >= contact_from)}\n")     # Z up -> Y up
    path = tmp_path / "ball.csv"
    path.write_text("".join(rows))
    return path


def test_a_track_that_starts_mid_flight_is_extended_back_to_its_release(tmp_path):
    """Thrown from 1.2 m, tracked from 0.3 s after: the fit goes back along its path to where it rose
    through the thrower's hand height (mocap_fit.RELEASE_HEIGHT)."""
    p0, v0 = np.array([0.0, -5.0, 1.2]), np.array([0.0, 6.0, 4.0])
    t = 0.3 + np.arange(30) / 60.0
    dt = t[:, None]
    pos = p0 + v0 * dt + 0.5 * np.array([0.0, 0.0, -9.81]) * dt ** 2
    fit = fit_throw(read_ball_csv(flight_csv(tmp_path, t, pos, 25)))
    assert fit.lead == pytest.approx(0.3, abs=1e-3) and fit.release_time == pytest.approx(0.0, abs=1e-3)
    assert fit.release == pytest.approx(p0, abs=1e-3) and fit.velocity == pytest.approx(v0, abs=1e-3)
    assert fit.flight_time == pytest.approx(t[25], abs=1e-3)
    plain = fit_throw(read_ball_csv(flight_csv(tmp_path, t, pos, 25)), release_height=None)
    assert plain.lead == 0.0 and plain.release == pytest.approx(pos[0], abs=1e-3)


def test_a_bounce_pass_is_fitted_on_its_last_arc(tmp_path):
    """A ball falling to the floor and bouncing up to the hands: the arc after the bounce is the throw."""
    t = np.arange(45) / 60.0
    down = np.array([0.0, -3.0, 1.0]) + np.array([0.0, 3.0, -1.0]) * t[:, None] \
        + 0.5 * np.array([0.0, 0.0, -9.81]) * t[:, None] ** 2
    hit = int(np.argmax(down[:, 2] < 0.12))                  # the ball (r 0.12) reaches the floor
    t_hit = t[hit]
    up_v = np.array([0.0, 3.0, 4.0])
    up = down[hit] + up_v * (t - t_hit)[:, None] + 0.5 * np.array([0.0, 0.0, -9.81]) * (t - t_hit)[:, None] ** 2
    pos = np.where((t < t_hit)[:, None], down, up)
    fit = fit_throw(read_ball_csv(flight_csv(tmp_path, t, pos, 40)))
    assert fit.bounce_time == pytest.approx(t_hit) and fit.lead == 0.0
    assert fit.residual_m < 1e-4                             # one arc: a clean fit (the CSV keeps 10 um)
    assert fit.velocity == pytest.approx(up_v - np.array([0.0, 0.0, 9.81]) * (fit.fit.t0 - t_hit), abs=1e-3)
    assert fit.release[2] > 0.0                              # released above the floor
