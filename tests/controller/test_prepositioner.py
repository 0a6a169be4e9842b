"""Prepositioner driven by synthetic kinematic walks (no plant): paper Secs. III.C-D, IV.B."""
import math

import numpy as np
import pytest

from controller.prepositioner import Prepositioner
from controller.prepositioner_signals import Method
from interface import ParameterError
from interface import geometry as g

R_I, R_E = g.L2 - g.L1, g.L1 + g.L2
DT = 0.002


def circle_walk(R=1.5, c=(2.0, 2.0), phi0=-math.pi / 2, direction=1, v=1.0, t_acc=1.0,
                s_end=20.0, d_hand=0.45, mismatch=0.0, t_turn=0.0, dt=DT):
    """Head on a circle (CCW for direction=1) with the hand d_hand ahead along the heading.

    Optionally the user first stands at the start facing ``tangent + mismatch`` and turns
    to the tangent within ``t_turn``.  Rows: t, head x/y, hand x/y, heading, walked s."""
    rows, t, s = [], 0.0, 0.0
    tang = phi0 + direction * math.pi / 2
    hx0, hy0 = c[0] + R * math.cos(phi0), c[1] + R * math.sin(phi0)
    while t < t_turn:
        f = tang + mismatch * (1.0 - t / t_turn)
        rows.append((t, hx0, hy0, hx0 + d_hand * math.cos(f), hy0 + d_hand * math.sin(f), f, 0.0))
        t += dt
    t1 = t
    while s < s_end:
        phi = phi0 + direction * s / R
        hx, hy = c[0] + R * math.cos(phi), c[1] + R * math.sin(phi)
        th = phi + direction * math.pi / 2
        rows.append((t, hx, hy, hx + d_hand * math.cos(th), hy + d_hand * math.sin(th), th, s))
        s += v * min(1.0, (t - t1) / t_acc) * dt
        t += dt
    return rows


def straight_walk(start=(0.5, 2.0), v=1.0, s_end=1.2, d_hand=0.45, dt=DT):
    rows, t, s = [], 0.0, 0.0
    while s < s_end:
        hx = start[0] + s
        rows.append((t, hx, start[1], hx + d_hand, start[1], 0.0, s))
        s += v * min(1.0, t) * dt
        t += dt
    return rows


def make(method, rows, **kw):
    _, hx, hy, dx, dy, th, _ = rows[0]
    m = kw.get("box_margin", 0.0)
    xl = min(g.BOX_X_MAX - m, max(g.BOX_X_MIN + m, dx + 0.805 * math.cos(th)))
    yl = min(g.BOX_Y_MAX - m, max(g.BOX_Y_MIN + m, dy + 0.805 * math.sin(th)))
    return Prepositioner(method=method, x_E0_x=dx, x_E0_y=dy, x_L0_x=xl, x_L0_y=yl,
                         x_head0_x=hx, x_head0_y=hy, **kw)


def run(p, rows, meas=None, dt=DT):
    """Kinematic PPU that tracks x_L_ref perfectly.  Returns an array with columns
    t, s, r, kappa, x_L_ref_x, x_L_ref_y, clipped, head_est_x, head_est_y, head_x, head_y,
    F_x, F_y, tail_x, tail_y, lambda."""
    out = []
    for i, (t, hx, hy, dx, dy, th, s) in enumerate(rows):
        out.append((t, s, math.hypot(dx - p.x_L_ref_x, dy - p.x_L_ref_y), p.kappa,
                    p.x_L_ref_x, p.x_L_ref_y, p.ref_clipped, p.x_head_est_x, p.x_head_est_y,
                    hx, hy, p.F_L_cmd_x, p.F_L_cmd_y, p.x_tail_x, p.x_tail_y, p.lambda_hand))
        p.x_E_x, p.x_E_y = dx, dy
        if meas is None:
            p.x_head_meas_x, p.x_head_meas_y, p.head_valid = hx, hy, True
        else:
            p.x_head_meas_x, p.x_head_meas_y, p.head_valid = meas[i]
        p.x_L_x, p.x_L_y = p.x_L_ref_x, p.x_L_ref_y
        p.v_L_x, p.v_L_y = p.v_L_ref_x, p.v_L_ref_y
        p.do_step(t, dt)
    return np.array(out, dtype=float)


@pytest.mark.parametrize("method", [0, 1, 2, 3])
def test_walking_straight_gives_kappa_pi_and_ref_ahead(method):
    rows = straight_walk()
    res = run(make(method, rows), rows)
    late = res[res[:, 1] > 0.8]
    assert np.allclose(late[:, 3], math.pi, atol=1e-6)
    # reference on the line head -> hand, beyond the hand, at r_opt
    assert np.allclose(late[:, 5], 2.0, atol=1e-6)
    assert np.allclose(late[:, 2], 0.805, atol=3e-3)     # one-step lag: v dt = 2 mm


@pytest.mark.parametrize("method", [1, 2, 3])
@pytest.mark.parametrize("direction", [1, -1])
def test_curve_sign_and_ppu_inside_the_curve(method, direction):
    rows = circle_walk(R=1.5, phi0=math.pi if direction == 1 else 0.0, direction=direction,
                       s_end=4.0)
    res = run(make(method, rows), rows)
    late = res[res[:, 1] > 2.0]
    if direction == 1:      # left curve
        assert np.all(late[:, 3] > math.pi + 0.05)
    else:
        assert np.all(late[:, 3] < math.pi - 0.05)
    # PPU reference inside the circle walked by the head (the hand is at radius ~1.57)
    rad = np.hypot(late[:, 4] - 2.0, late[:, 5] - 2.0)
    assert np.all(rad < 1.5 - 0.1)
    # whereas max distance puts it outside the circle (where the box does not clip it)
    res0 = run(make(0, rows), rows)
    free = res0[(res0[:, 1] > 2.0) & (res0[:, 6] == 0)]
    assert len(free) > 100
    assert np.all(np.hypot(free[:, 4] - 2.0, free[:, 5] - 2.0) > 1.5)


@pytest.mark.parametrize("method", [1, 2, 3])
def test_kappa_bounded_on_a_tight_circle_for_several_laps(method):
    R = 1.2
    rows = circle_walk(R=R, phi0=math.pi, s_end=3.5 * 2 * math.pi * R)    # 3.5 laps, rope 5 m > R
    p = make(method, rows)
    res = run(p, rows)
    k = res[:, 3]
    assert np.all(k >= p.kappa_min - 1e-9) and np.all(k <= p.kappa_max + 1e-9)
    # the state is bounded too: the tail stays within the rope length of the head
    d_tail = np.hypot(res[:, 13] - res[:, 7], res[:, 14] - res[:, 8])
    assert np.all(d_tail <= p.L_tail + 1e-9)
    # and kappa does not sweep: it keeps a left-curve value after the first lap
    assert np.all(k[res[:, 1] > 2 * math.pi * R] > math.pi)


@pytest.mark.parametrize("method", [0, 1, 2, 3])
def test_reference_inside_box_and_force_within_limits(method):
    rows = circle_walk(R=1.8, phi0=math.pi, s_end=8.0)
    p = make(method, rows, F_L_max=400.0)
    res = run(p, rows)
    assert np.all(res[:, 4] >= p.x_L_min - 1e-12) and np.all(res[:, 4] <= p.x_L_max + 1e-12)
    assert np.all(res[:, 5] >= p.y_L_min - 1e-12) and np.all(res[:, 5] <= p.y_L_max + 1e-12)
    assert np.all(np.abs(res[:, 11:13]) <= 400.0 + 1e-9)


def test_box_margin_and_clip_flag():
    rows = circle_walk(R=1.8, phi0=math.pi, s_end=8.0)
    p = make(0, rows, box_margin=0.1)
    res = run(p, rows)
    assert res[:, 6].any()
    assert res[:, 4].max() <= p.x_L_max - 0.1 + 1e-12 and res[:, 4].min() >= p.x_L_min + 0.1 - 1e-12


def test_pd_pushes_towards_reference_and_saturates():
    p = Prepositioner()
    p.x_L_x, p.x_L_y = 1.99, 2.0          # PPU 1 cm behind the reference in x
    p.do_step(0.0, 0.001)
    assert p.F_L_cmd_x == pytest.approx(p.Kp_L * (p.x_L_ref_x - 1.99), rel=1e-6)
    p.x_L_x = 1.0                          # far away: clipped
    p.do_step(0.001, 0.001)
    assert p.F_L_cmd_x == p.F_L_max
    p.x_L_x, p.v_L_x = 2.0, 5.0            # moving fast past it: damping opposes
    p.do_step(0.002, 0.001)
    assert p.F_L_cmd_x == -p.F_L_max


@pytest.mark.parametrize("mass", [60.0, 120.0])
def test_pd_gains_give_about_2_hz_well_damped(mass):
    p = Prepositioner()
    wn = math.sqrt(p.Kp_L / mass)
    zeta = p.Kd_L / (2.0 * math.sqrt(p.Kp_L * mass))
    assert 1.5 < wn / (2 * math.pi) < 3.0
    assert 0.7 < zeta < 1.3


def test_reference_speed_is_rate_limited():
    rows = circle_walk(R=1.2, phi0=math.pi, s_end=6.0, mismatch=math.pi / 2, t_turn=0.5)
    p = make(1, rows)
    res = run(p, rows)
    v = np.hypot(np.diff(res[:, 4]), np.diff(res[:, 5])) / DT
    assert v.max() <= p.v_L_ref_max * (1 + 1e-9)


def test_r_in_workspace_on_the_s1_circle_proposed_methods_vs_max_distance():
    """Sec. IV.C: on the 20 m circular walk the max-distance method drives the PPU into the
    box limits and the hand to the inner singularity; the rope methods keep r inside."""
    rows = circle_walk(R=1.5, phi0=-math.pi / 2, s_end=20.0)    # user model's S1 start
    for method in (1, 2, 3):
        res = run(make(method, rows), rows)
        r = res[res[:, 1] > 1.0][:, 2]
        assert R_I < r.min() and r.max() < R_E, (method, r.min(), r.max())
    res0 = run(make(0, rows), rows)
    r0 = res0[res0[:, 1] > 1.0][:, 2]
    assert r0.min() < R_I


@pytest.mark.parametrize("method", [1, 2, 3])
def test_startup_design_turn_then_walk(method):
    """A user who turns by 90 deg on the spot before walking: a taut tail laid behind the
    initial facing (startup 0) puts kappa far off and the hand near r_i; the held-straight
    tail released after s_release (startup 2, default) does not."""
    rows = circle_walk(R=1.5, phi0=-0.75 * math.pi, s_end=6.0, mismatch=math.pi / 2, t_turn=1.0)
    r_taut = run(make(method, rows, startup=0), rows)[:, 2]
    r_new = run(make(method, rows), rows)[:, 2]
    r_slack = run(make(method, rows, startup=1), rows)[:, 2]
    assert r_taut.min() < R_I
    assert r_new.min() > R_I + 0.05
    assert r_slack.min() > R_I


def test_virtual_head_method_ignores_measurements_and_safety_pushes_back():
    rows = straight_walk(s_end=1.0)
    p1, p2 = make(2, rows), make(2, rows)
    rng = np.random.default_rng(3)
    garbage = [(rng.uniform(0, 4), rng.uniform(0, 4), bool(rng.random() < 0.5)) for _ in rows]
    a, b = run(p1, rows), run(p2, rows, meas=garbage)
    assert np.array_equal(a[:, 2:9], b[:, 2:9])
    # the virtual head trails the hand by L_head
    assert math.hypot(p1.x_head_est_x - p1.x_E_x, p1.x_head_est_y - p1.x_E_y) == pytest.approx(0.5)
    # hand pulled back 0.4 m towards the body: head and tail pushed back in parallel
    hx0, tx0 = p1.x_head_est_x, p1.x_tail_x
    x = p1.x_E_x
    for i in range(200):
        p1.x_E_x = x - 0.002 * (i + 1)
        p1.do_step(0.0, DT)
        assert math.hypot(p1.x_head_est_x - p1.x_E_x, p1.x_head_est_y - p1.x_E_y) >= 0.3 - 1e-9
    assert p1.x_head_est_x < hx0 - 0.15 and p1.x_tail_x < tx0 - 0.15
    assert p1.kappa == pytest.approx(math.pi)


def test_method1_dropout_keeps_offset_to_the_hand():
    rows = straight_walk(s_end=1.0)
    meas = [(hx, hy, t < 0.8) for (t, hx, hy, *_r) in rows]
    res = run(make(1, rows), rows, meas=meas)
    err = np.hypot(res[:, 7] - res[:, 9], res[:, 8] - res[:, 10])
    assert err.max() < 2.5 * 1.0 * DT        # one-step delay of the held input, v dt


def test_no_direct_feedthrough_and_t0_from_parameters():
    p = Prepositioner()
    before = p.values("output")
    p.x_E_x, p.x_L_x, p.x_head_meas_x = 3.0, 1.0, 0.2
    assert p.values("output") == before          # inputs alone do not change outputs
    q = Prepositioner()
    assert q.values("output") == before          # t = 0 outputs from parameters only
    assert before["F_L_cmd_x"] == 0.0 and before["x_L_ref_x"] == q.x_L0_x


@pytest.mark.parametrize("kw, name", [
    (dict(r_opt=0.40), "r_opt"),
    (dict(r_opt=1.0), "r_opt"),
    (dict(l1=0.3, l2=0.4, r_opt=0.805), "r_opt"),
    (dict(method=Method.ROPE, L_tail=0.0), "L_tail"),
    (dict(method=Method.VIRTUAL, L_head=0.0), "L_head"),
    (dict(method=Method.FUSED, r_safety=0.0), "r_safety"),
    (dict(method=Method.VIRTUAL, r_safety=0.5, L_head=0.5), "r_safety, L_head"),
    (dict(kappa_min=3.2), "kappa_min, kappa_max"),
    (dict(kappa_max=3.0), "kappa_min, kappa_max"),
    (dict(method=max(Method) + 1), "method"),
    (dict(method=min(Method) - 1), "method"),
    (dict(x_L0_x=3.5), "x_L0_x, x_L0_y"),
    (dict(x_L0_x=1.195), "x_L0, x_E0"),
    (dict(x_L_min=2.0, x_L_max=2.1, box_margin=0.1), "x_L_min, x_L_max"),
])
def test_bad_parameters_are_refused_naming_the_variable(kw, name):
    with pytest.raises(ParameterError) as e:
        Prepositioner(**kw)
    assert e.value.name == name
    assert name.split(",")[0] in str(e.value)


def test_method0_accepts_zero_rope():
    Prepositioner(method=0, L_tail=0.0)


def test_method4_reference_acceleration_is_limited_and_brakes_in_time():
    """Method 4's reference x_L_ref accelerates at most a_L_ref_max (and moves at most v_L_ref_max);
    without the limit the same start (user turned 90 degrees from the walk) steps it far harder.
    With the edge budget (C12; off here: v_on above the walk) the limits are v_L_ref_edge and
    a_L_ref_edge where it acts, never more."""
    rows = circle_walk(R=1.2, phi0=math.pi, s_end=6.0, mismatch=math.pi / 2, t_turn=0.5)
    acc = {}
    for a, v_on in ((4.0, 100.0), (0.0, 100.0), (4.0, 1.05)):
        p = make(int(Method.CONSTRAINED), rows, a_L_ref_max=a, v_on=v_on)
        res = run(p, rows)
        v = np.diff(res[:, 4:6], axis=0) / DT
        v_max = p.v_L_ref_max if v_on > 10.0 else max(p.v_L_ref_max, p.v_L_ref_edge)
        assert np.hypot(v[:, 0], v[:, 1]).max() <= v_max * (1 + 1e-9)
        acc[a, v_on] = np.hypot(*np.diff(v, axis=0).T).max() / DT
    assert acc[4.0, 100.0] <= 4.0 * (1 + 1e-9)
    assert acc[0.0, 100.0] > 10.0 * 4.0
    assert acc[4.0, 1.05] <= max(4.0, p.a_L_ref_edge) * (1 + 1e-9)


def test_method4_reference_is_gentler_while_the_user_stands():
    """Standing (the user turns on the spot by 90 degrees for 1.5 s before walking off), method 4's
    reference accelerates at most a_L_ref_stand; the same start with a_L_ref_stand = a_L_ref_max moves it
    harder, so the limit binds; walking, it may use a_L_ref_max."""
    rows = circle_walk(R=1.2, phi0=math.pi, s_end=4.0, mismatch=math.pi / 2, t_turn=1.5)
    n_stand = sum(1 for r in rows if r[0] < 1.5)
    acc = {}
    for stand in (4.0, 8.0):
        p = make(int(Method.CONSTRAINED), rows, a_L_ref_max=8.0, a_L_ref_stand=stand)
        res = run(p, rows)
        v = np.diff(res[:, 4:6], axis=0) / DT
        a = np.hypot(*np.diff(v, axis=0).T) / DT
        acc[stand] = a[:n_stand - 2].max(), a.max()
    assert acc[4.0][0] <= 4.0 * (1 + 1e-9)
    assert acc[8.0][0] > 4.0 * 1.2
    assert max(acc[4.0][1], acc[8.0][1]) <= 8.0 * (1 + 1e-9)


def test_reference_acceleration_limit_stops_at_a_fixed_target_in_the_least_time():
    """Rest to rest over 1 m with v = 1.5 m/s, a = 4 m/s^2: the trapezoid's d/v + v/a = 1.04 s,
    no overshoot beyond 1 um (braking in time, in discrete steps)."""
    p = Prepositioner(x_L0_x=2.0, x_L0_y=2.0)
    p.initialize()
    t, d = 0.0, []
    while t < 1.5:
        p._track(3.0, 2.0, 1e-3, 4.0)
        d.append(3.0 - p.x_L_ref_x)
        t += 1e-3
    d = np.array(d)
    assert d.min() >= -1e-6                 # (the continuous sqrt(2 a n) overshoots 0.75 mm)
    t_arrive = (np.argmax(d < 1e-6) + 1) * 1e-3
    assert 1.0 / 1.5 + 1.5 / 4.0 - 0.01 <= t_arrive <= 1.1 * (1.0 / 1.5 + 1.5 / 4.0)
