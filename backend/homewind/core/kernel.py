"""The return simulator's closed loop, compiled (numba) or interpreted: one definition for every method and preset.

:func:`advance` moves every batch element (one draw of one method at one loss instant)
through the return steps k0 ≤ k < k1, each element on its own: what it needs of its
context (the loss instant), its draw and its job (method + parameters) is read from the
flat arrays that ``core.simulator`` packs; its state lives in one row of ``fs`` (floats)
and ``ist`` (ints) between calls, so the random numbers are handed over a chunk of steps at
a time and the memory stays bounded. The step, per element (DESIGN §5, §6, §6.1):

1. wind w = γ·R(Δθ)·base_k + gust_k, base = the context's return wind series (recorded,
   mirrored forward wind, frozen estimate or constant; the last value held), gusts an
   Ornstein–Uhlenbeck recursion;
2. the airflow reading: ``replayed`` γ·a_F,j (mirror or chronological index) or ``sensor``
   R(−δψ)·(w − v_prev)/k_true + σ_a·n + bias;
3. the method's command (believed frame), see ``_command``;
4. the vehicle: turn by the heading bias δψ, scale (1 + ε), clip |u| ≤ u_max, first-order lag
   (none when lag = 1), ground velocity v = u + κ·w, position += v·Δt;
5. the vertical profile: retrace methods replay the reversed forward heights; straight-line
   methods either climb, cruise and descend as holds (``holds``) or climb and glide while
   cruising (``overlapped``), then land vertically once their own stop criterion holds;
   they time out at T_max (landing where they are).

Only +, −, ×, ÷, sqrt, hypot, min and max happen here; every sine, cosine and exponential
is computed by numpy before (``core.simulator``), so the loop's numbers do not depend on
numba's math library. Units: SI, angles as cos/sin pairs.
"""

from __future__ import annotations

import math
import threading
import types

import numpy as np

# libm's hypot, as numba compiles math.hypot: CPython's own math.hypot rounds differently in about
# 0.6 % of cases, numpy's is the C library's, so the interpreted and the compiled kernel agree bit
# for bit (tests/core/test_kernel_engines.py)
hypot = np.hypot
prange = range  # numba.prange in the compiled namespace (compiled())

# method codes (retrace methods first: code <= RETRACE_MAX)
REPLAY, WPM, TRETRACE, BEARING, TRIANGLE, LASSO, FLOW = 0, 1, 2, 3, 4, 5, 6
RETRACE_MAX = TRETRACE
CLIMB, CRUISE, DESCEND = 0, 1, 2

TAPER_M = 10.0  # [m] straight-line methods slow down linearly within this distance of the believed home
G_MIN_MS = 1.0  # [m/s] below this ground speed at cruise air speed, a wind-triangle method uses u_max
GLIDE_MIN_SPEED_MS = 0.5  # [m/s] floor of the ground speed the glide slope divides by (no division by ~0)
FLOW_WIND_TAU_S = 3.0  # [s] flow: time constant of the wind estimate from flow − commanded air velocity
FLOW_ENGAGE_TOL_M = 1e-6  # [m] flow: the optical flow works at or below flow_height_m (+ round-off)
CLIP_CHECK = 0.99  # below 99 % of u_max² the squared speed cannot round past the limit: skip the hypotenuse
TIME_EPS_S = 1e-9  # [s] round-off allowance of the time-limit and climb comparisons (turn 1's)

# context floats cf[c, ·]
(C_DT, C_KAPPA, C_LAG, C_UMAX, C_SIGMA_A, C_BIAS_N, C_BIAS_E, C_GLO, C_GHI, C_PHI, C_KICK, C_GSIG,
 C_KTRUE, C_CRUISE, C_TMAX, C_HRESCUE, C_RHOME, C_CLIMB_DT, C_DESC_DT, C_DESC_RATE, C_TOUCH,
 C_FLOWH, C_SFLOW, C_SFLOWF) = range(24)
N_CF = 24
# context ints ci[c, ·]
(CI_NFWD, CI_OFF_F, CI_OFF_UP, CI_OFF_H, CI_H, CI_STEPS_STR, CI_PER_SAMPLE, CI_REPLAYED, CI_CHRONO,
 CI_OVERLAP, CI_AIRFRAME, CI_BYCMD, CI_REC_STEPS) = range(13)
N_CI = 13
# per context and draw cd[c, d, ·]
CD_GRUN, CD_CTH, CD_STH, CD_CPS, CD_SPS, CD_SCALE, CD_KB, CD_WH_N, CD_WH_E = range(9)
N_CD = 9
# job ints ji[j, ·] and floats jf[j, ·]
JI_CTX, JI_METHOD, JI_PLUS = range(3)
N_JI = 3
JF_EPS, JF_CLIP, JF_LCN, JF_LIN, JF_LCE, JF_LIE = range(6)
N_JF = 6
# element float state fs[b, ·]
(S_PN, S_PE, S_URN, S_URE, S_VPN, S_VPE, S_UP, S_PATH, S_BN, S_BE, S_LN, S_LE, S_FLOWN, S_WEN, S_WEE,
 S_DIRN, S_DIRE, S_DUR, S_GN, S_GE, S_TDONE, S_AMN, S_AME) = range(23)
N_FS = 23
# element int state ist[b, ·]
I_PHASE, I_ACTIVE, I_STOP, I_FINISHED, I_CLIPPED, I_EXEC, I_ENGAGED, I_REC, I_ROUTE_N = range(9)
N_IS = 9


def _ground_speed(whn, whe, dn, de, uc, umax):
    """Ground speed [m/s] along the unit direction (dn, de) at air speed ``uc`` in the wind (whn, whe);
    at ``umax`` when ``uc`` makes less than G_MIN_MS; ≤ 0 when not even ``umax`` makes headway."""
    wpar = whn * dn + whe * de
    wperp = whn * de - whe * dn
    disc = uc * uc - wperp * wperp
    g = wpar + math.sqrt(disc) if disc > 0.0 else -1.0
    if g < G_MIN_MS:
        disc = umax * umax - wperp * wperp
        g = wpar + math.sqrt(disc) if disc > 0.0 else -1.0
    return g


def _toward_home(bn, be, dist, whn, whe, cruise, umax, airframe):
    """A wind-triangle command (air velocity, believed frame) straight at the believed home,
    its ground speed [m/s] and whether it makes headway.

    ``airframe``: fly at air speed ``cruise`` (u_max when that makes no headway), the ground
    track on the line home; else turn 1's rule, ground speed ``cruise`` and u = v_des − ŵ.
    Both taper the ground speed within TAPER_M of the believed home.
    """
    if airframe:
        if not dist > 0.0:
            return 0.0 - whn, 0.0 - whe, GLIDE_MIN_SPEED_MS
        dn = -bn / dist
        de = -be / dist
        g = _ground_speed(whn, whe, dn, de, cruise, umax)
        if g <= 0.0:  # not even u_max makes headway: full air speed at home, the wind wins
            return umax * dn, umax * de, GLIDE_MIN_SPEED_MS
        speed = g * min(1.0, dist / TAPER_M)
        return dn * speed - whn, de * speed - whe, g
    speed = cruise * min(1.0, dist / TAPER_M)
    ratio = speed / dist if dist > 0.0 else 0.0
    vdn = -bn * ratio
    vde = -be * ratio
    if not dist > 0.0:
        vdn = 0.0
        vde = 0.0
    return vdn - whn, vde - whe, cruise


def _element(b, k0, k1, cf, ci, cd, fwd_v, fwd_a, fwd_up, wind_base, ji, jf, el_job, el_draw, el_alpha, el_beta,
            el_route, el_wind, fs, ist, g_u, gust_n, sens_n, flow_n, route, wind_rec):
    """One element through the chunk (the step of the module docstring); 1 when it is still active after."""
    if ist[b, I_ACTIVE] == 0:
        return 0
    j = el_job[b]
    c = ji[j, JI_CTX]
    m = ji[j, JI_METHOD]
    d = el_draw[b]
    retrace = m <= RETRACE_MAX
    n_fwd = ci[c, CI_NFWD]
    steps = n_fwd if retrace else ci[c, CI_STEPS_STR]
    off_f = ci[c, CI_OFF_F]
    off_h = ci[c, CI_OFF_H]
    h_len = ci[c, CI_H]
    dt = cf[c, C_DT]
    kappa = cf[c, C_KAPPA]
    lag = cf[c, C_LAG]
    umax = cf[c, C_UMAX]
    cruise = cf[c, C_CRUISE]
    rhome = cf[c, C_RHOME]
    cth = cd[c, d, CD_CTH]
    sth = cd[c, d, CD_STH]
    cps = cd[c, d, CD_CPS]
    sps = cd[c, d, CD_SPS]
    msps = -sps
    scale = cd[c, d, CD_SCALE]
    kb = cd[c, d, CD_KB]
    whn = cd[c, d, CD_WH_N]
    whe = cd[c, d, CD_WH_E]
    replayed = ci[c, CI_REPLAYED] == 1
    overlap = ci[c, CI_OVERLAP] == 1 or m == FLOW
    airframe = ci[c, CI_AIRFRAME] == 1
    bycmd = ci[c, CI_BYCMD] == 1
    slot = el_route[b]
    wslot = el_wind[b]
    k = ist[b, I_EXEC]
    while k < k1 and k < steps:
        i = k - k0
        # 1. wind
        if ci[c, CI_PER_SAMPLE] == 1:
            g = cf[c, C_GLO] + (cf[c, C_GHI] - cf[c, C_GLO]) * g_u[i, d]
        else:
            g = cd[c, d, CD_GRUN]
        if k == 0:
            gn = cf[c, C_GSIG] * gust_n[i, d, 0]
            ge = cf[c, C_GSIG] * gust_n[i, d, 1]
        else:
            gn = cf[c, C_PHI] * fs[b, S_GN] + cf[c, C_KICK] * gust_n[i, d, 0]
            ge = cf[c, C_PHI] * fs[b, S_GE] + cf[c, C_KICK] * gust_n[i, d, 1]
        fs[b, S_GN] = gn
        fs[b, S_GE] = ge
        hk = off_h + (k if k < h_len else h_len - 1)
        bn = wind_base[hk, 0]
        be = wind_base[hk, 1]
        wn = g * (bn * cth - be * sth) + gn
        we = g * (bn * sth + be * cth) + ge
        if wslot >= 0:
            wind_rec[wslot, k, 0] = wn
            wind_rec[wslot, k, 1] = we
        if k < ci[c, CI_REC_STEPS]:
            ist[b, I_REC] += 1
        kwn = kappa * wn
        kwe = kappa * we
        vpn = fs[b, S_VPN]
        vpe = fs[b, S_VPE]
        if k == 0:
            fs[b, S_URN] = vpn - kwn
            fs[b, S_URE] = vpe - kwe
        # 2. airflow reading
        if replayed:
            if ci[c, CI_CHRONO] == 1:
                jr = k if k < n_fwd - 1 else n_fwd - 1
            else:
                jr = n_fwd - 1 - k
                if jr < 0:
                    jr = 0
            rn = g * fwd_a[off_f + jr, 0]
            re = g * fwd_a[off_f + jr, 1]
        else:
            dn = wn - vpn
            de = we - vpe
            rn = dn * cps - de * msps
            re = dn * msps + de * cps
            rn /= cf[c, C_KTRUE]
            re /= cf[c, C_KTRUE]
            rn += cf[c, C_SIGMA_A] * sens_n[i, d, 0]
            re += cf[c, C_SIGMA_A] * sens_n[i, d, 1]
            rn += cf[c, C_BIAS_N]
            re += cf[c, C_BIAS_E]
        # 3. the method's command
        phase = ist[b, I_PHASE]
        cruising = retrace or phase == CRUISE
        rem = 0.0
        gs = GLIDE_MIN_SPEED_MS
        jm = n_fwd - 1 - k  # the mirrored forward step of a retrace method
        if m == REPLAY:
            cn = -fwd_v[off_f + jm, 0]
            ce = -fwd_v[off_f + jm, 1]
        elif m == WPM:
            plus = ji[j, JI_PLUS] == 1
            eps = jf[j, JF_EPS]
            clip = jf[j, JF_CLIP]
            alpha = el_alpha[b]
            beta = el_beta[b]
            nb = -beta if plus else beta
            fn = -1.0
            afn = fwd_a[off_f + jm, 0]
            if not ((afn == 0.0) if eps == 0.0 else (abs(afn) <= eps)):
                r = rn / afn
                if clip > 0.0:
                    r = min(max(r, -clip), clip)
                fn = r * nb - alpha
            fe = -1.0
            afe = fwd_a[off_f + jm, 1]
            if not ((afe == 0.0) if eps == 0.0 else (abs(afe) <= eps)):
                r = re / afe
                if clip > 0.0:
                    r = min(max(r, -clip), clip)
                fe = r * nb - alpha
            cn = fn * fwd_v[off_f + jm, 0]
            ce = fe * fwd_v[off_f + jm, 1]
        elif m == TRETRACE:
            cn = -fwd_v[off_f + jm, 0] - whn
            ce = -fwd_v[off_f + jm, 1] - whe
        elif m == BEARING:
            cn = 0.0
            ce = 0.0
            if cruising:
                dur = fs[b, S_DUR]
                flown = fs[b, S_FLOWN]
                if flown >= dur - TIME_EPS_S:
                    ist[b, I_STOP] = 1
                if ist[b, I_STOP] == 0:
                    frac = min(max((dur - flown) / dt, 0.0), 1.0)
                    fs[b, S_FLOWN] = flown + dt
                    sp = cruise * frac
                    cn = sp * fs[b, S_DIRN]
                    ce = sp * fs[b, S_DIRE]
                rem = max(dur - fs[b, S_FLOWN], 0.0) * cruise
                gs = cruise
        elif m == LASSO:
            bn_ = fs[b, S_BN] + fs[b, S_LN] * dt
            be_ = fs[b, S_BE] + fs[b, S_LE] * dt
            fs[b, S_BN] = bn_
            fs[b, S_BE] = be_
            cn = 0.0
            ce = 0.0
            if cruising:
                dist = hypot(bn_, be_)
                if dist < rhome:
                    ist[b, I_STOP] = 1
                pn = jf[j, JF_LCN] * rn + jf[j, JF_LIN]
                pe = jf[j, JF_LCE] * re + jf[j, JF_LIE]
                sp = min(max(hypot(pn, pe), 0.5), umax)
                sp = min(sp, dist / dt)
                if ist[b, I_STOP] == 0 and dist > 0.0:
                    ratio = sp / dist
                    cn = -bn_ * ratio
                    ce = -be_ * ratio
                rem = dist
                gs = sp
            fs[b, S_LN] = cn
            fs[b, S_LE] = ce
        else:  # TRIANGLE, FLOW: wind triangle on the believed position
            wen = fs[b, S_WEN]
            wee = fs[b, S_WEE]
            if k > 0:
                if m == FLOW and ist[b, I_ENGAGED] == 1:
                    # optical flow measured the motion of step k − 1, through the (biased) compass
                    mn = vpn * cps - vpe * msps
                    me = vpn * msps + vpe * cps
                    sig = cf[c, C_SFLOW] + cf[c, C_SFLOWF] * hypot(vpn, vpe)
                    mn += sig * flow_n[i, d, 0]
                    me += sig * flow_n[i, d, 1]
                    fs[b, S_BN] = fs[b, S_BN] + mn * dt
                    fs[b, S_BE] = fs[b, S_BE] + me * dt
                    # wind = measured ground velocity − the air velocity its own response model
                    # says it flew (the command through the vehicle's lag)
                    a = dt / FLOW_WIND_TAU_S
                    wen = wen + ((mn - fs[b, S_AMN]) - wen) * a
                    wee = wee + ((me - fs[b, S_AME]) - wee) * a
                    fs[b, S_WEN] = wen
                    fs[b, S_WEE] = wee
                else:
                    if bycmd and m == FLOW:  # no sensor: the air velocity its response model gives
                        incn = fs[b, S_AMN] + wen
                        ince = fs[b, S_AME] + wee
                    elif bycmd:  # no sensor: the air velocity it commanded (turn 1), plus ŵ
                        incn = fs[b, S_LN] + wen
                        ince = fs[b, S_LE] + wee
                    else:  # (−k·a_B + ŵ)·Δt: the calibrated reading measures −u
                        incn = rn * -kb
                        ince = re * -kb
                        incn += wen
                        ince += wee
                    incn *= dt
                    ince *= dt
                    fs[b, S_BN] = fs[b, S_BN] + incn
                    fs[b, S_BE] = fs[b, S_BE] + ince
            if m == FLOW:
                ist[b, I_ENGAGED] = 1 if fs[b, S_UP] <= cf[c, C_FLOWH] + FLOW_ENGAGE_TOL_M else 0
            bn_ = fs[b, S_BN]
            be_ = fs[b, S_BE]
            dist = hypot(bn_, be_)
            if not cruising and m == FLOW and ist[b, I_ENGAGED] == 1:
                # the vision sensor holds the position over the believed home while it lands
                cn, ce, gs = _toward_home(bn_, be_, dist, wen, wee, cruise, umax, airframe)
            elif not cruising:
                cn = 0.0 - wen
                ce = 0.0 - wee
            else:
                if dist < rhome:
                    ist[b, I_STOP] = 1
                if ist[b, I_STOP] == 1:
                    cn = 0.0 - wen
                    ce = 0.0 - wee
                else:
                    cn, ce, gs = _toward_home(bn_, be_, dist, wen, wee, cruise, umax, airframe)
                rem = dist
            if bycmd or m == FLOW:
                fs[b, S_LN] = cn
                fs[b, S_LE] = ce
            if m == FLOW:  # its model of its own air velocity: the command through the lag
                fs[b, S_AMN] = fs[b, S_AMN] + (cn - fs[b, S_AMN]) * lag
                fs[b, S_AME] = fs[b, S_AME] + (ce - fs[b, S_AME]) * lag
        # 4. the vehicle
        un = cn * cps + ce * msps
        ue = cn * sps + ce * cps
        un *= scale
        ue *= scale
        # |u| > u_max, decided on the exact hypotenuse, which is only needed near or above the limit
        if un * un + ue * ue > CLIP_CHECK * umax * umax:
            sp = hypot(un, ue)
            if sp > umax:
                ist[b, I_CLIPPED] = 1
                f = umax / max(sp, 1e-300)
                un = un * f
                ue = ue * f
        if lag == 1.0:
            urn = un
            ure = ue
        else:
            urn = fs[b, S_URN]
            ure = fs[b, S_URE]
            urn = urn + (un - urn) * lag
            ure = ure + (ue - ure) * lag
        fs[b, S_URN] = urn
        fs[b, S_URE] = ure
        vn = urn + kwn
        ve = ure + kwe
        fs[b, S_PN] = fs[b, S_PN] + vn * dt
        fs[b, S_PE] = fs[b, S_PE] + ve * dt
        fs[b, S_PATH] = fs[b, S_PATH] + math.sqrt(vn * vn + ve * ve) * dt  # a length: no need of hypot's care
        fs[b, S_VPN] = vn
        fs[b, S_VPE] = ve
        # 5. the vertical profile and the end of the run
        t_next = (k + 1) * dt
        done = False
        if retrace:
            up = fwd_up[ci[c, CI_OFF_UP] + (jm if jm > 0 else 0)]
            if k == steps - 1:
                ist[b, I_FINISHED] = 1
                done = True
        else:
            up = fs[b, S_UP]
            if overlap:
                if phase == CRUISE:
                    h_top = cf[c, C_FLOWH] if m == FLOW else cf[c, C_HRESCUE]
                    h_t = min(h_top, cf[c, C_TOUCH] + cf[c, C_DESC_RATE] * (rem / max(gs, GLIDE_MIN_SPEED_MS)))
                    up = up + min(max(h_t - up, -cf[c, C_DESC_DT]), cf[c, C_CLIMB_DT])
            elif phase == CLIMB:
                up = min(up + cf[c, C_CLIMB_DT], cf[c, C_HRESCUE])
                if up >= cf[c, C_HRESCUE] - TIME_EPS_S:
                    phase = CRUISE
            if cruising and ist[b, I_STOP] == 1 and phase == CRUISE:
                ist[b, I_FINISHED] = 1
                phase = DESCEND
            if t_next >= cf[c, C_TMAX] - TIME_EPS_S and phase != DESCEND:
                done = True
            if phase == DESCEND:
                up = max(up - cf[c, C_DESC_DT], 0.0)
                if up <= 0.0:
                    done = True
            fs[b, S_UP] = up
            ist[b, I_PHASE] = phase
        if slot >= 0:
            n_r = ist[b, I_ROUTE_N]
            route[slot, n_r, 0] = t_next
            route[slot, n_r, 1] = fs[b, S_PN]
            route[slot, n_r, 2] = fs[b, S_PE]
            route[slot, n_r, 3] = up
            ist[b, I_ROUTE_N] = n_r + 1
        k += 1
        if done:
            fs[b, S_TDONE] = t_next
            ist[b, I_ACTIVE] = 0
            break
    ist[b, I_EXEC] = k
    if k >= steps:
        ist[b, I_ACTIVE] = 0
    return 1 if ist[b, I_ACTIVE] == 1 else 0


def advance(k0, k1, cf, ci, cd, fwd_v, fwd_a, fwd_up, wind_base, ji, jf, el_job, el_draw, el_alpha, el_beta,
            el_route, el_wind, fs, ist, g_u, gust_n, sens_n, flow_n, route, wind_rec):
    """Run every active element from its next step up to step k1 − 1 (the chunk starting at k0).

    ``g_u`` (K, D), ``gust_n``/``sens_n``/``flow_n`` (K, D, 2) are the chunk's standardised
    random numbers (noise.Noise), row i = step k0 + i. ``route`` (R, H + 1, 4) receives
    (t [s from t0], north, east, up) of the elements with a route slot; ``wind_rec`` (W, H, 2)
    the wind [m/s] of the elements with a wind slot. Returns the number of elements still active.
    """
    n_active = 0
    for b in range(el_job.shape[0]):
        n_active += _element(b, k0, k1, cf, ci, cd, fwd_v, fwd_a, fwd_up, wind_base, ji, jf, el_job, el_draw, el_alpha, el_beta,
            el_route, el_wind, fs, ist, g_u, gust_n, sens_n, flow_n, route, wind_rec)
    return n_active


def advance_parallel(order, k0, k1, cf, ci, cd, fwd_v, fwd_a, fwd_up, wind_base, ji, jf, el_job, el_draw, el_alpha,
                     el_beta, el_route, el_wind, fs, ist, g_u, gust_n, sens_n, flow_n, route, wind_rec):
    """:func:`advance` with the elements spread over the cores (each element is independent: the same numbers).

    ``order`` is a permutation of the elements: each core takes a contiguous block of it, so an
    order that interleaves the jobs (long retraces, short straight returns) balances the cores.
    """
    n_active = 0
    for i in prange(order.shape[0]):
        b = order[i]
        n_active += _element(b, k0, k1, cf, ci, cd, fwd_v, fwd_a, fwd_up, wind_base, ji, jf, el_job, el_draw, el_alpha, el_beta,
            el_route, el_wind, fs, ist, g_u, gust_n, sens_n, flow_n, route, wind_rec)
    return n_active



def empty_route(n: int, length: int) -> np.ndarray:
    """A route buffer for ``n`` elements of up to ``length`` recorded steps (plus the start)."""
    return np.zeros((max(n, 1), length + 1, 4))


# -- the compiled kernel -------------------------------------------------------------------------------
# The functions above are plain Python: that is the kernel interpreted, what a small batch runs on
# in a process that has not loaded numba (a `homewind rescue --draws 1`: importing numba and loading
# the cached machine code costs ~0.7 s, interpreting the batch ~0.1 s). compiled() gives the same
# functions compiled by numba (cached on disk next to this file), cloned into a namespace of their
# own so that the plain ones stay plain.
_JITTED = (("_ground_speed", {}), ("_toward_home", {}), ("_element", {}), ("advance", {}),
           ("advance_parallel", {"parallel": True}))
_compiled: types.SimpleNamespace | None = None
_compile_lock = threading.Lock()


def compiled() -> types.SimpleNamespace:
    """``advance`` and ``advance_parallel`` compiled by numba (``cache=True, nogil=True``), once per process."""
    global _compiled
    with _compile_lock:
        if _compiled is None:
            import numba

            ns = dict(globals())
            ns["prange"] = numba.prange
            for name, options in _JITTED:
                fn = globals()[name]
                clone = types.FunctionType(fn.__code__, ns, fn.__name__, fn.__defaults__, fn.__closure__)
                clone.__qualname__, clone.__module__, clone.__doc__ = fn.__qualname__, fn.__module__, fn.__doc__
                ns[name] = numba.njit(cache=True, nogil=True, **options)(clone)
            _compiled = types.SimpleNamespace(advance=ns["advance"], advance_parallel=ns["advance_parallel"])
        return _compiled


def is_compiled() -> bool:
    """True once :func:`compiled` has run in this process (numba is loaded: compiling costs nothing more)."""
    return _compiled is not None
