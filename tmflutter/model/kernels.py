"""The compiled core: every numba function of the project, in one module.

numba's on-disk cache checks only the source file of a cached function, not the files of the
functions it calls, so a kernel split over modules would keep running stale code after an edit.
Keeping all jitted code here makes any change recompile all of it.  ``aero`` and ``simulate``
re-export what they use; the physics is documented there.

No function here is compiled with fastmath: with LLVM's reassociation and contraction allowed, a
kernel loaded from numba's cache ran other machine code than the same kernel compiled in the process
(the cached object code is emitted apart from the JIT's), so one identification gave two answers —
2e-7 of H apart on the gimballed G5, enough to flip the fast method's fallback on a borderline tail
fit — by whether the cache was warm.  Without it the two agree to the bit; the loops are no slower
(G5 rigid 0.164 against 0.169 s, elastic 2.25 against 2.14 s per operating point, in one run).
"""

import math

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

# Three-state approximation of Wagner's function, φ(s) = 1 − Σ A_i exp(−B_i s), s = U t / b.
# Coefficients: our least-squares fit of 1 − Σ A_i p/(p + B_i) to the exact Theodorsen function
# C(k) over 0.003 ≤ k ≤ 3 with C(∞) = 1/2 imposed (ΣA_i = 1/2).  The classic two-state R. T. Jones
# form misses |C(k)| by up to 2.1 %; this one stays within 0.5 % and 0.3° for 0.01 ≤ k ≤ 1.
WAGNER_A = np.array([0.06801, 0.27978, 0.15221])
WAGNER_B = np.array([0.02153, 0.13914, 0.52353])


# Column layout of the section table (all vectors in the frame of the section's body).  The hot
# loop reads only the first 21 rows: with W = g − ω × p (g = v_air − v_origin),
# W·e = g·e − ω·(p × e) at the three-quarter-chord point p_34.  The other points follow from it:
# p_mid × e_n = p_34 × e_n + (c/4) e_s, and the moment of a force a_c e_c + a_n e_n at the quarter
# chord is a_c (p_34 × e_c) + a_n (p_34 × e_n + (c/2) e_s).
E_C, E_N, E_S = 0, 3, 6
A_C, A_N = 9, 12          # p_34 × e_c, p_34 × e_n
CHORD, WIDTH, CL0, CLA, CMA, CD0 = 15, 16, 17, 18, 19, 20
P_QC, P_34, P_MID = 21, 24, 27  # the points themselves, for reference and checks
N_COLUMNS = 30
# Unsteady state per section: three Wagner states; α, w_mid and α̇ of the previous step; the
# per-step decay and ramp factors of the three states.
X_1, ALPHA_PREV, W_MID_PREV, ALPHA_DOT_PREV, DECAY_1, RAMP_1 = 0, 3, 4, 5, 6, 9
W_MID_PREV2, ALPHA_DOT_PREV2 = 12, 13  # two steps back, for the second-order rates
INFLOW_STEADY = 14  # the section's steady induced velocity along the shaft [m/s] (``unsteady-inflow``)
N_STATES = 15
# Kernel scratch rows: the three load components, the body flow spread over the sections
# (g, ω), then α, α_eff and the non-circulatory lift and moment of the unsteady model.
ALPHA, ALPHA_EFF, LIFT_NC, MOMENT_NC = 9, 10, 11, 12
# With induced inflow: the shaft axis in the section's body frame, the section's position in the
# disc (nacelle y and z from the hub centre) and its induced velocity.
SHAFT, DISC_Y, DISC_Z, INDUCED = 13, 16, 17, 18
N_WORK = 19
# Kernel parameters: rho, v_air (3), dt, unsteady flag; then the induced inflow (``inflow``):
# on/off, the states frozen (a test hook), the hub body (disc centre) and the non-spinning body
# whose axes are the disc's (nacelle), the radius; the Pitt–Peters gains and per-step decays of
# the uniform and the two first-harmonic states, the trimmed thrust they are perturbations of;
# the three states themselves [m/s] and the last step's thrust and its first moments in the disc.
P_RHO, P_V_AIR, P_DT, P_UNSTEADY = 0, 1, 4, 5
P_INFLOW, P_FROZEN, P_HUB_BODY, P_DISC_BODY, P_RADIUS = 6, 7, 8, 9, 10
P_GAIN_0, P_GAIN_H, P_DECAY_0, P_DECAY_H, P_THRUST_TRIM = 11, 12, 13, 14, 15
P_V0, P_VY, P_VZ = 16, 17, 18
P_THRUST, P_MOMENT_Y, P_MOMENT_Z = 19, 20, 21
N_PARAMS = 22


# atan(u) = u P(u²) for |u| ≤ tan(π/12): our Chebyshev fit of degree 8 in u², max error 1.1e-16.
_ATAN_POLY = (1.0000000000000002, -0.33333333333325721, 0.1999999999776689, -0.14285714006300615,
              0.11111092923420481, -0.09090228639746982, 0.076770730752427449, -0.064637310567144821,
              0.043713874736035871)
_TAN_PI_12 = math.tan(math.pi / 12.0)
_SQRT3 = math.sqrt(3.0)


@numba.njit(cache=True, inline="always", error_model="numpy")
def fast_atan2(y, x):
    """atan2(y, x) to within a few ulp, branch-free so that the section loop vectorizes
    (libm's atan2 is a call and half the kernel's cost).  Differs from libm only at (±0, −0).

    Reduction: t = min(|x|, |y|)/max(|x|, |y|) in [0, 1]; for t > tan(π/12),
    atan t = π/6 + atan((√3 t − 1)/(√3 + t)) brings the argument into |u| ≤ tan(π/12).
    """
    ax = abs(x)
    ay = abs(y)
    big = max(ax, ay)
    t = min(ax, ay) / (big if big > 0.0 else 1.0)
    reduce = t > _TAN_PI_12
    reduced = (_SQRT3 * t - 1.0) / (_SQRT3 + t)  # computed always: a select vectorizes, a branch does not
    u = reduced if reduce else t
    u2 = u * u
    p = _ATAN_POLY[8]
    p = p * u2 + _ATAN_POLY[7]
    p = p * u2 + _ATAN_POLY[6]
    p = p * u2 + _ATAN_POLY[5]
    p = p * u2 + _ATAN_POLY[4]
    p = p * u2 + _ATAN_POLY[3]
    p = p * u2 + _ATAN_POLY[2]
    p = p * u2 + _ATAN_POLY[1]
    p = p * u2 + _ATAN_POLY[0]
    a = (math.pi / 6.0 if reduce else 0.0) + u * p
    a = 0.5 * math.pi - a if ay > ax else a
    a = math.pi - a if x < 0.0 else a
    return math.copysign(a, y)


@numba.njit(cache=True, inline="always")
def _body_flow(xpos, xmat, cvel, subtree_com, root_body, b, vax, vay, vaz):
    """Air velocity relative to the body origin, g = v_air − v_o, and the body's angular velocity ω,
    both in the body frame."""
    ox, oy, oz = xpos[b, 0], xpos[b, 1], xpos[b, 2]
    wx, wy, wz = cvel[b, 0], cvel[b, 1], cvel[b, 2]
    # cvel's linear part is the velocity of the point at the root subtree's COM
    dx = ox - subtree_com[root_body, 0]
    dy = oy - subtree_com[root_body, 1]
    dz = oz - subtree_com[root_body, 2]
    gx = vax - (cvel[b, 3] + wy * dz - wz * dy)
    gy = vay - (cvel[b, 4] + wz * dx - wx * dz)
    gz = vaz - (cvel[b, 5] + wx * dy - wy * dx)
    return (xmat[b, 0] * gx + xmat[b, 3] * gy + xmat[b, 6] * gz,
            xmat[b, 1] * gx + xmat[b, 4] * gy + xmat[b, 7] * gz,
            xmat[b, 2] * gx + xmat[b, 5] * gy + xmat[b, 8] * gz,
            xmat[b, 0] * wx + xmat[b, 3] * wy + xmat[b, 6] * wz,
            xmat[b, 1] * wx + xmat[b, 4] * wy + xmat[b, 7] * wz,
            xmat[b, 2] * wx + xmat[b, 5] * wy + xmat[b, 8] * wz)


@numba.njit(cache=True, inline="always")
def _dot_g_w(sec, s, e, a, glx, gly, glz, wlx, wly, wlz):
    # W·e at the point p with a = p × e:  (g − ω × p)·e = g·e − ω·(p × e)
    return (glx * sec[e, s] + gly * sec[e + 1, s] + glz * sec[e + 2, s]
            - wlx * sec[a, s] - wly * sec[a + 1, s] - wlz * sec[a + 2, s])


@numba.njit(cache=True)
def _induced_geometry(xpos, xmat, b, sec, s0, s1, state, work, params):
    """Per section of body ``b``: the shaft axis in the body frame, the position in the disc and
    the induced velocity v = v_steady(r) + v_0 + (v_y y + v_z z)/R along the shaft (Pitt–Peters:
    uniform plus linear first harmonics)."""
    h, d = int(params[P_HUB_BODY]), int(params[P_DISC_BODY])
    # disc axes (world): the columns of the nacelle body's rotation
    ex0, ex1, ex2 = xmat[d, 0], xmat[d, 3], xmat[d, 6]
    ey0, ey1, ey2 = xmat[d, 1], xmat[d, 4], xmat[d, 7]
    ez0, ez1, ez2 = xmat[d, 2], xmat[d, 5], xmat[d, 8]
    # the same axes in the frame of body b (Rᵀ e)
    sx = (xmat[b, 0] * ex0 + xmat[b, 3] * ex1 + xmat[b, 6] * ex2,
          xmat[b, 1] * ex0 + xmat[b, 4] * ex1 + xmat[b, 7] * ex2,
          xmat[b, 2] * ex0 + xmat[b, 5] * ex1 + xmat[b, 8] * ex2)
    yb = (xmat[b, 0] * ey0 + xmat[b, 3] * ey1 + xmat[b, 6] * ey2,
          xmat[b, 1] * ey0 + xmat[b, 4] * ey1 + xmat[b, 7] * ey2,
          xmat[b, 2] * ey0 + xmat[b, 5] * ey1 + xmat[b, 8] * ey2)
    zb = (xmat[b, 0] * ez0 + xmat[b, 3] * ez1 + xmat[b, 6] * ez2,
          xmat[b, 1] * ez0 + xmat[b, 4] * ez1 + xmat[b, 7] * ez2,
          xmat[b, 2] * ez0 + xmat[b, 5] * ez1 + xmat[b, 8] * ez2)
    rx, ry, rz = xpos[b, 0] - xpos[h, 0], xpos[b, 1] - xpos[h, 1], xpos[b, 2] - xpos[h, 2]
    y0 = rx * ey0 + ry * ey1 + rz * ey2
    z0 = rx * ez0 + ry * ez1 + rz * ez2
    inv_r = 1.0 / params[P_RADIUS]
    for s in range(s0, s1):
        y = y0 + sec[P_QC, s] * yb[0] + sec[P_QC + 1, s] * yb[1] + sec[P_QC + 2, s] * yb[2]
        z = z0 + sec[P_QC, s] * zb[0] + sec[P_QC + 1, s] * zb[1] + sec[P_QC + 2, s] * zb[2]
        work[SHAFT, s] = sx[0]
        work[SHAFT + 1, s] = sx[1]
        work[SHAFT + 2, s] = sx[2]
        work[DISC_Y, s] = y
        work[DISC_Z, s] = z
        work[INDUCED, s] = (state[INFLOW_STEADY, s] + params[P_V0]
                            + (params[P_VY] * y + params[P_VZ] * z) * inv_r)


@numba.njit(cache=True)
def _spread_flow(xpos, xmat, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params):
    """The flow of each body spread over its sections (work rows 3–8: g = v_air − v_origin and ω,
    body frame), the induced velocity included (air through the disc at −v along the shaft)."""
    flow = work[3:9]
    inflow = params[P_INFLOW] > 0.5
    for bi in range(bodies.shape[0]):
        b = bodies[bi]
        f = _body_flow(xpos, xmat, cvel, subtree_com, root_body, b, params[1], params[2], params[3])
        s0, s1 = starts[bi], starts[bi + 1]
        for s in range(s0, s1):
            for j in range(6):
                flow[j, s] = f[j]
        if inflow:
            _induced_geometry(xpos, xmat, b, sec, s0, s1, state, work, params)
            for s in range(s0, s1):
                v = work[INDUCED, s]
                for j in range(3):
                    flow[j, s] -= v * work[SHAFT + j, s]


@numba.njit(cache=True)
def init_aero_state(xpos, xmat, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params):
    """Set the unsteady states to the steady values of the current flow and fix the per-step
    factors of the Wagner states at the current speed (exact to first order about a steady state)."""
    dt = params[P_DT]
    _spread_flow(xpos, xmat, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params)
    flow = work[3:9]
    for s in range(sec.shape[1]):
        Wc, Wn = _relative_flow(flow, sec, s)
        U = math.sqrt(Wc * Wc + Wn * Wn)
        alpha = fast_atan2(Wn, -Wc)
        for i in range(3):
            state[X_1 + i, s] = WAGNER_A[i] * alpha
            h = WAGNER_B[i] * U / (0.5 * sec[CHORD, s]) * dt
            e = math.exp(-h)
            state[DECAY_1 + i, s] = e
            state[RAMP_1 + i, s] = 1.0 - (1.0 - e) / h if h > 1e-6 else 0.5 * h
        alpha_dot = flow[3, s] * sec[E_S, s] + flow[4, s] * sec[E_S + 1, s] + flow[5, s] * sec[E_S + 2, s]
        state[ALPHA_PREV, s] = alpha
        state[W_MID_PREV, s] = state[W_MID_PREV2, s] = Wn - 0.25 * sec[CHORD, s] * alpha_dot
        state[ALPHA_DOT_PREV, s] = state[ALPHA_DOT_PREV2, s] = alpha_dot


@numba.njit(cache=True)
def advance_inflow(sec, work, params):
    """Thrust and its first moments in the disc from this step's section loads, and the Pitt–Peters
    states one step on (exact for loads held over the step), unless frozen."""
    thrust = moment_y = moment_z = 0.0
    for s in range(sec.shape[1]):
        ac, an = work[0, s], work[1, s]
        f = (ac * (sec[E_C, s] * work[SHAFT, s] + sec[E_C + 1, s] * work[SHAFT + 1, s]
                   + sec[E_C + 2, s] * work[SHAFT + 2, s])
             + an * (sec[E_N, s] * work[SHAFT, s] + sec[E_N + 1, s] * work[SHAFT + 1, s]
                     + sec[E_N + 2, s] * work[SHAFT + 2, s]))
        thrust += f
        moment_y += work[DISC_Y, s] * f
        moment_z += work[DISC_Z, s] * f
    params[P_THRUST] = thrust
    params[P_MOMENT_Y] = moment_y
    params[P_MOMENT_Z] = moment_z
    if params[P_FROZEN] < 0.5:
        e0, eh = params[P_DECAY_0], params[P_DECAY_H]
        params[P_V0] = e0 * params[P_V0] + (1.0 - e0) * params[P_GAIN_0] * (thrust - params[P_THRUST_TRIM])
        params[P_VY] = eh * params[P_VY] + (1.0 - eh) * params[P_GAIN_H] * moment_y
        params[P_VZ] = eh * params[P_VZ] + (1.0 - eh) * params[P_GAIN_H] * moment_z


@numba.njit(cache=True, error_model="numpy")
def _section_loads_quasi_steady(flow, sec, work, rho):
    half_rho = 0.5 * rho
    for s in range(sec.shape[1]):
        Wc, Wn = _relative_flow(flow, sec, s)
        U = math.sqrt(Wc * Wc + Wn * Wn)
        alpha = fast_atan2(Wn, -Wc)
        cl = sec[CL0, s] + sec[CLA, s] * alpha
        cd = sec[CD0, s]
        k = half_rho * U * sec[CHORD, s] * sec[WIDTH, s]
        # lift along (W_n e_c − W_c e_n)/U, drag along (W_c e_c + W_n e_n)/U
        work[0, s] = k * (cl * Wn + cd * Wc)
        work[1, s] = k * (cd * Wn - cl * Wc)
        work[2, s] = k * U * sec[CHORD, s] * sec[CMA, s] * alpha


@numba.njit(cache=True, inline="always")
def _relative_flow(flow, sec, s):
    # W_c, W_n at the three-quarter chord
    Wc = (flow[0, s] * sec[E_C, s] + flow[1, s] * sec[E_C + 1, s] + flow[2, s] * sec[E_C + 2, s]
          - flow[3, s] * sec[A_C, s] - flow[4, s] * sec[A_C + 1, s] - flow[5, s] * sec[A_C + 2, s])
    Wn = (flow[0, s] * sec[E_N, s] + flow[1, s] * sec[E_N + 1, s] + flow[2, s] * sec[E_N + 2, s]
          - flow[3, s] * sec[A_N, s] - flow[4, s] * sec[A_N + 1, s] - flow[5, s] * sec[A_N + 2, s])
    return Wc, Wn


# The unsteady model runs in three loops so that the two heavy ones vectorize (a loop that writes
# many scratch rows does not: the compiler gives up proving that they do not overlap).
@numba.njit(cache=True, error_model="numpy")
def _section_alpha(flow, sec, work):
    for s in range(sec.shape[1]):
        Wc, Wn = _relative_flow(flow, sec, s)
        work[ALPHA, s] = fast_atan2(Wn, -Wc)


@numba.njit(cache=True, error_model="numpy")
def _advance_wagner_states(state, work):
    # α_eff from the circulatory lag; a loop of few output rows vectorizes
    one_minus_a_sum = 1.0 - (WAGNER_A[0] + WAGNER_A[1] + WAGNER_A[2])
    a1, a2, a3 = WAGNER_A[0], WAGNER_A[1], WAGNER_A[2]
    for s in range(state.shape[1]):
        alpha = work[ALPHA, s]
        alpha_prev = state[ALPHA_PREV, s]
        d_alpha = alpha - alpha_prev
        e1, e2, e3 = state[DECAY_1, s], state[DECAY_1 + 1, s], state[DECAY_1 + 2, s]
        x1 = e1 * state[X_1, s] + a1 * ((1.0 - e1) * alpha_prev + state[RAMP_1, s] * d_alpha)
        x2 = e2 * state[X_1 + 1, s] + a2 * ((1.0 - e2) * alpha_prev + state[RAMP_1 + 1, s] * d_alpha)
        x3 = e3 * state[X_1 + 2, s] + a3 * ((1.0 - e3) * alpha_prev + state[RAMP_1 + 2, s] * d_alpha)
        state[X_1, s] = x1
        state[X_1 + 1, s] = x2
        state[X_1 + 2, s] = x3
        state[ALPHA_PREV, s] = alpha
        work[ALPHA_EFF, s] = one_minus_a_sum * alpha + x1 + x2 + x3


@numba.njit(cache=True, error_model="numpy")
def _non_circulatory(flow, sec, state, work, rho, dt):
    # apparent-mass lift and moment per unit span from the rates of w_mid and α̇
    half_inv_dt = 0.5 / dt
    pi_rho = math.pi * rho
    for s in range(sec.shape[1]):
        Wc, Wn = _relative_flow(flow, sec, s)
        U = math.sqrt(Wc * Wc + Wn * Wn)
        alpha_dot = flow[3, s] * sec[E_S, s] + flow[4, s] * sec[E_S + 1, s] + flow[5, s] * sec[E_S + 2, s]
        w_mid = Wn - 0.25 * sec[CHORD, s] * alpha_dot
        # second-order backward differences: (3 y_n − 4 y_n−1 + y_n−2) / 2Δt = iω y (1 + (ωΔt)²/3), no
        # phase lag to second order (a first-order difference lags by ωΔt/2)
        w_mid_dot = (3.0 * w_mid - 4.0 * state[W_MID_PREV, s] + state[W_MID_PREV2, s]) * half_inv_dt
        alpha_ddot = (3.0 * alpha_dot - 4.0 * state[ALPHA_DOT_PREV, s] + state[ALPHA_DOT_PREV2, s]) * half_inv_dt
        state[W_MID_PREV2, s] = state[W_MID_PREV, s]
        state[ALPHA_DOT_PREV2, s] = state[ALPHA_DOT_PREV, s]
        state[W_MID_PREV, s] = w_mid
        state[ALPHA_DOT_PREV, s] = alpha_dot
        bh = 0.5 * sec[CHORD, s]
        mass = pi_rho * bh * bh
        work[LIFT_NC, s] = mass * w_mid_dot
        work[MOMENT_NC, s] = -mass * bh * (0.5 * w_mid_dot + 0.5 * U * alpha_dot + 0.125 * bh * alpha_ddot)


@numba.njit(cache=True, error_model="numpy")
def _section_loads_unsteady(flow, sec, work, rho):
    half_rho = 0.5 * rho
    for s in range(sec.shape[1]):
        Wc, Wn = _relative_flow(flow, sec, s)
        U = math.sqrt(Wc * Wc + Wn * Wn)
        alpha_eff = work[ALPHA_EFF, s]
        width = sec[WIDTH, s]
        cl = sec[CL0, s] + sec[CLA, s] * alpha_eff
        cd = sec[CD0, s]
        k = half_rho * U * sec[CHORD, s] * width
        work[0, s] = k * (cl * Wn + cd * Wc)
        work[1, s] = k * (cd * Wn - cl * Wc) + work[LIFT_NC, s] * width
        work[2, s] = k * U * sec[CHORD, s] * sec[CMA, s] * alpha_eff + work[MOMENT_NC, s] * width


@numba.njit(cache=True, error_model="numpy")
def apply_aero_loads(xpos, xmat, xipos, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params,
                     xfrc_applied):
    """Compute strip-theory loads of all sections and write them to ``xfrc_applied``.

    Reads the body poses and velocities of the current MuJoCo state (after ``mj_step1``); for the
    unsteady model (``params[P_UNSTEADY]`` set) advances the section states by one step, from states set by
    ``init_aero_state``.  ``sec`` is the section table transposed, (N_COLUMNS, n_sec); ``work`` is
    scratch of shape (N_WORK, n_sec).  The section loop runs over all sections at once (it vectorizes);
    the per-body flow is spread over the sections before it and the loads gathered per body after.
    """
    rho = params[P_RHO]
    flow = work[3:9]
    _spread_flow(xpos, xmat, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params)
    if params[P_UNSTEADY] > 0.5:
        _section_alpha(flow, sec, work)
        _advance_wagner_states(state, work)
        _non_circulatory(flow, sec, state, work, rho, params[P_DT])
        _section_loads_unsteady(flow, sec, work, rho)
    else:
        _section_loads_quasi_steady(flow, sec, work, rho)
    if params[P_INFLOW] > 0.5:
        advance_inflow(sec, work, params)
    for bi in range(bodies.shape[0]):
        b = bodies[bi]
        # force a_c e_c + a_n e_n at the quarter chord and moment a_m e_s, summed about the body origin
        fx = fy = fz = 0.0
        mx = my = mz = 0.0
        for s in range(starts[bi], starts[bi + 1]):
            ac, an = work[0, s], work[1, s]
            am = work[2, s] + 0.5 * sec[CHORD, s] * an
            fx += ac * sec[E_C, s] + an * sec[E_N, s]
            fy += ac * sec[E_C + 1, s] + an * sec[E_N + 1, s]
            fz += ac * sec[E_C + 2, s] + an * sec[E_N + 2, s]
            mx += ac * sec[A_C, s] + an * sec[A_N, s] + am * sec[E_S, s]
            my += ac * sec[A_C + 1, s] + an * sec[A_N + 1, s] + am * sec[E_S + 1, s]
            mz += ac * sec[A_C + 2, s] + an * sec[A_N + 2, s] + am * sec[E_S + 2, s]
        # back to the world frame, moment shifted from the body origin to the body COM
        Fx = xmat[b, 0] * fx + xmat[b, 1] * fy + xmat[b, 2] * fz
        Fy = xmat[b, 3] * fx + xmat[b, 4] * fy + xmat[b, 5] * fz
        Fz = xmat[b, 6] * fx + xmat[b, 7] * fy + xmat[b, 8] * fz
        Mx = xmat[b, 0] * mx + xmat[b, 1] * my + xmat[b, 2] * mz
        My = xmat[b, 3] * mx + xmat[b, 4] * my + xmat[b, 5] * mz
        Mz = xmat[b, 6] * mx + xmat[b, 7] * my + xmat[b, 8] * mz
        ex, ey, ez = xpos[b, 0] - xipos[b, 0], xpos[b, 1] - xipos[b, 1], xpos[b, 2] - xipos[b, 2]
        xfrc_applied[b, 0] = Fx
        xfrc_applied[b, 1] = Fy
        xfrc_applied[b, 2] = Fz
        xfrc_applied[b, 3] = Mx + ey * Fz - ez * Fy
        xfrc_applied[b, 4] = My + ez * Fx - ex * Fz
        xfrc_applied[b, 5] = Mz + ex * Fy - ey * Fx


@intrinsic
def _call_model_data(typingctx, function, model_ptr, data_ptr):
    """Call a C function ``void f(const mjModel*, mjData*)`` given as an integer address."""
    sig = types.void(types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        void_ptr = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [void_ptr, void_ptr])
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(fn, [builder.inttoptr(args[1], void_ptr), builder.inttoptr(args[2], void_ptr)])
        return context.get_dummy_value()

    return sig, codegen


@numba.njit(cache=True)
def _aero_step(step1, step2, model_ptr, data_ptr, n, xpos, xmat, xipos, cvel, subtree_com, root_body, bodies, starts,
               sec, state, work, params, xfrc_applied, aero_on):
    """One MuJoCo step with the strip-theory loads between its two halves (the flow states start at
    their steady values in the first step)."""
    _call_model_data(step1, model_ptr, data_ptr)
    if aero_on:
        if n == 0:
            init_aero_state(xpos, xmat, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params)
        apply_aero_loads(xpos, xmat, xipos, cvel, subtree_com, root_body, bodies, starts, sec, state,
                         work, params, xfrc_applied)
    _call_model_data(step2, model_ptr, data_ptr)


@numba.njit(cache=True)
def run_loop(step1, step2, model_ptr, data_ptr, n_steps, qpos, qvel, qfrc_applied, carrier_q, carrier_d,
              traj_q, traj_v, traj_a, armature, spin_q, spin_d, spin0, spin_rate, dt, sensordata, force_adr, torque_adr,
              xpos, xmat, xipos, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params,
              xfrc_applied, aero_on, out_loads, out_spin, out_inflow):
    for n in range(n_steps):
        out_inflow[n, 0] = params[P_V0]
        out_inflow[n, 1] = params[P_VY]
        out_inflow[n, 2] = params[P_VZ]
        for j in range(6):
            qpos[carrier_q[j]] = traj_q[n, j]
            qvel[carrier_d[j]] = traj_v[n, j]
            qfrc_applied[carrier_d[j]] = armature * traj_a[n, j]
        # the spin is prescribed as well: its armature holds the rate, the overwrite removes the
        # O(1/armature) drift that the aerodynamic torque would leave after a pulse
        spin = spin0 + spin_rate * n * dt
        qpos[spin_q] = spin
        qvel[spin_d] = spin_rate
        _aero_step(step1, step2, model_ptr, data_ptr, n, xpos, xmat, xipos, cvel, subtree_com, root_body, bodies,
                   starts, sec, state, work, params, xfrc_applied, aero_on)
        # sensor values after the step belong to the state before it
        c, s = math.cos(spin), math.sin(spin)
        for base, off in ((force_adr, 0), (torque_adr, 3)):
            vx, vy, vz = sensordata[base], sensordata[base + 1], sensordata[base + 2]
            out_loads[n, off] = -vx
            out_loads[n, off + 1] = -(c * vy - s * vz)
            out_loads[n, off + 2] = -(s * vy + c * vz)
        out_spin[n] = spin




@numba.njit(cache=True)
def run_free_loop(step1, step2, model_ptr, data_ptr, n_steps, qpos, qvel, spin_q, spin_d, spin0, spin_rate, dt,
                  xpos, xmat, xipos, cvel, subtree_com, root_body, bodies, starts, sec, state, work, params,
                  xfrc_applied, aero_on, record_q, record_d, out_q, out_v):
    """The propeller on a free (spring-supported) mount: only the spin is prescribed; the
    positions and velocities of the DOFs ``record_q``/``record_d`` are recorded before each step."""
    for n in range(n_steps):
        spin = spin0 + spin_rate * n * dt
        qpos[spin_q] = spin
        qvel[spin_d] = spin_rate
        for j in range(record_q.shape[0]):
            out_q[n, j] = qpos[record_q[j]]
            out_v[n, j] = qvel[record_d[j]]
        _aero_step(step1, step2, model_ptr, data_ptr, n, xpos, xmat, xipos, cvel, subtree_com, root_body, bodies,
                   starts, sec, state, work, params, xfrc_applied, aero_on)
