"""The return simulator (DESIGN §6, §6.1): one closed loop for every method, flown a batch at a time.

A :class:`Job` is one method (a :class:`~homewind.core.methods.Policy`) at one loss instant
(a :class:`~homewind.core.context.ReturnContext`), over ``draws`` draws (times ``repeat``
parameter cells sharing them, for the α/β sweep). :func:`simulate_jobs` packs any number
of jobs, across methods and instants, into flat arrays and runs ``core.kernel.advance``
over them a chunk of :data:`~homewind.core.noise.CHUNK` steps at a time (the random numbers
of a chunk are generated once for every job: common random numbers, DESIGN §6). The
kernel's module docstring is the definition of a step.

Per (instant, draw), computed here with numpy (the only transcendental functions of a
run): γ for the run, cos/sin of the wind rotation Δθ and of the heading bias δψ, the speed
scale 1 + ε, the belief's calibration k_belief = k·(1 + σ_k·n) and its frozen wind
estimate ŵ + (k_belief − k)·ā, and the believed start (the dead-reckoned P̂0, or the last
GNSS fix + N(0, σ_fix)). Units: SI, angles in degrees in the scenario.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from homewind.core import budget
from homewind.core import kernel as K
from homewind.core.context import ReturnContext
from homewind.core.loss import ForwardRecord
from homewind.core.methods import Policy
from homewind.core.noise import CHUNK, Noise
from homewind.core.scenario import NO_AIRFLOW_GUST

K_BELIEF_MIN = 0.05  # a calibration error draw never makes k_belief (nearly) zero or negative
# Batches of at least this many elements run on every core (``kernel.advance_parallel``): below it
# the threads cost more than they save. One parallel batch at a time (the lock): a second concurrent
# request (the API's other worker thread) runs serially, so the cores are shared, never oversubscribed,
# and a threading layer that is not thread-safe is never entered twice.
PARALLEL_MIN_ELEMENTS = 64
_parallel_lock = threading.Lock()
# float state held per element (~25 numbers) and route/wind buffers: callers keep batches
# under this many elements (the loss sweep and the α/β sweep split larger requests)
MAX_ELEMENTS = 200_000
# [element-steps, the work() bound] the most a batch may be to run on the interpreted kernel in a
# process without numba loaded: ~8 µs per element-step interpreted, so at most ~0.4 s, against ~0.7 s
# to import numba and load the compiled kernel (`homewind rescue --preset paper --draws 1` of the
# 15-minute survey: 20 000, 0.13 s interpreted)
INTERPRET_MAX_ELEMENT_STEPS = 50_000
_interpreted = 0  # element-steps this process has interpreted so far
_interpreted_lock = threading.Lock()


@dataclass
class Job:
    """One method at one instant: ``repeat`` cells × ``draws`` elements; ``route`` records draw 0 of cell 0."""

    policy: Policy
    ctx: ReturnContext
    repeat: int = 1
    route: bool = True
    record_wind: bool = False


@dataclass
class SimOutput:
    """Per batch element of a job (repeat·draws, element b = cell·draws + draw): ``landing`` (B, 2) [m],
    ``finished`` (B,) the method ended on its own criterion before T_max (retrace methods: always),
    ``return_time`` [s], ``path_length`` [m], ``clipped`` (any step with |u| > u_max), ``recorded_share``
    (share of the return steps whose wind came from the log), ``steps`` (return steps flown); ``route``
    of element 0 (t [s from t0], north, east, up [m]); ``wind`` (steps, B, 2) [m/s] when recorded
    (zeros after an element's last step)."""

    landing: np.ndarray
    finished: np.ndarray
    return_time: np.ndarray
    path_length: np.ndarray
    clipped: np.ndarray
    recorded_share: np.ndarray
    steps: np.ndarray | None = None
    route: dict = field(default_factory=dict)
    wind: np.ndarray | None = None


def fit_gusts(rec: ForwardRecord) -> tuple[float, float]:
    """(σ_g [m/s], τ_g [s]) of the forward wind: std about the mean, and the 1/e autocorrelation lag."""
    if not rec.has_airflow or rec.steps < 10:
        return NO_AIRFLOW_GUST
    x = np.column_stack([rec.w_north, rec.w_east])
    x = x - x.mean(axis=0)
    sigma = float(np.sqrt(np.mean(x**2)))
    if sigma == 0:
        return 0.0, NO_AIRFLOW_GUST[1]
    n = x.shape[0]
    spec = np.fft.rfft(x, 2 * n, axis=0)
    acf = np.fft.irfft(np.abs(spec) ** 2, axis=0)[:n].sum(axis=1)
    below = np.flatnonzero(acf / acf[0] < math.exp(-1))
    lag = (below[0] if below.size else n) * rec.dt
    return sigma, float(max(lag, rec.dt))


def _context_rows(ctx: ReturnContext) -> tuple[list[float], list[int]]:
    """The kernel's per-context floats and ints (offsets filled in by the caller)."""
    sc, dt = ctx.scenario, ctx.dt
    gust_sigma, gust_tau = sc.gust_sigma, sc.gust_tau_s  # always set: plan.prepare fits them when the preset does not
    phi = math.exp(-dt / gust_tau)
    lag = 1.0 - math.exp(-dt / sc.tau_v_s) if sc.tau_v_s > 0 else 1.0
    cf = [0.0] * K.N_CF
    cf[K.C_DT], cf[K.C_KAPPA], cf[K.C_LAG], cf[K.C_UMAX] = dt, sc.kappa, lag, ctx.u_max
    cf[K.C_SIGMA_A], cf[K.C_BIAS_N], cf[K.C_BIAS_E] = sc.sigma_a, sc.bias_a_north, sc.bias_a_east
    cf[K.C_GLO], cf[K.C_GHI] = sc.gamma_lo, sc.gamma_hi
    cf[K.C_PHI], cf[K.C_KICK], cf[K.C_GSIG] = phi, gust_sigma * math.sqrt(1.0 - phi * phi), gust_sigma
    cf[K.C_KTRUE], cf[K.C_CRUISE], cf[K.C_TMAX], cf[K.C_HRESCUE] = ctx.k_true, ctx.cruise, ctx.t_max, ctx.h_rescue
    cf[K.C_RHOME], cf[K.C_CLIMB_DT], cf[K.C_DESC_DT] = ctx.r_home, sc.climb_rate * dt, sc.descent_rate * dt
    cf[K.C_DESC_RATE], cf[K.C_TOUCH], cf[K.C_FLOWH] = sc.descent_rate, sc.touchdown_height_m, sc.flow_height_m
    cf[K.C_SFLOW], cf[K.C_SFLOWF] = sc.sigma_flow, sc.sigma_flow_frac
    ci = [0] * K.N_CI
    ci[K.CI_NFWD], ci[K.CI_H], ci[K.CI_STEPS_STR] = ctx.rec.steps, ctx.wind_base.shape[0], ctx.steps_straight
    ci[K.CI_PER_SAMPLE] = int(sc.gamma_mode == "per_sample")
    ci[K.CI_REPLAYED] = int(sc.reading == "replayed")
    ci[K.CI_CHRONO] = int(sc.reading_order == "chronological")
    ci[K.CI_OVERLAP] = int(sc.vertical_profile == "overlapped")
    ci[K.CI_AIRFRAME] = int(sc.cruise_rule == "airframe")
    ci[K.CI_BYCMD] = int(not ctx.has_airflow)
    ci[K.CI_REC_STEPS] = ctx.recorded_steps
    return cf, ci


def _per_draw(ctx: ReturnContext, noise: Noise) -> np.ndarray:
    """(D, N_CD) per-draw numbers of one context (module docstring)."""
    sc = ctx.scenario
    out = np.empty((noise.draws, K.N_CD))
    out[:, K.CD_GRUN] = sc.gamma_lo + (sc.gamma_hi - sc.gamma_lo) * noise.gamma_u
    theta = np.deg2rad(sc.sigma_theta_deg) * noise.theta_n
    out[:, K.CD_CTH], out[:, K.CD_STH] = np.cos(theta), np.sin(theta)
    psi = np.deg2rad(sc.sigma_psi_deg * noise.psi_n + sc.heading_bias_deg)
    out[:, K.CD_CPS], out[:, K.CD_SPS] = np.cos(psi), np.sin(psi)
    out[:, K.CD_SCALE] = 1.0 + sc.sigma_eps * noise.eps_n
    if sc.sigma_k > 0:
        kb = np.maximum(ctx.k * (1.0 + sc.sigma_k * noise.k_n), K_BELIEF_MIN)
        out[:, K.CD_KB] = kb
        out[:, K.CD_WH_N] = ctx.w_hat[0] + (kb - ctx.k) * ctx.a_hat[0]
        out[:, K.CD_WH_E] = ctx.w_hat[1] + (kb - ctx.k) * ctx.a_hat[1]
    else:  # exactly the context's k and ŵ (no error drawn)
        out[:, K.CD_KB] = ctx.k
        out[:, K.CD_WH_N], out[:, K.CD_WH_E] = ctx.w_hat[0], ctx.w_hat[1]
    return out


def believed_start(ctx: ReturnContext, noise: Noise) -> np.ndarray:
    """(D, 2) [m] where each draw's drone believes it is at t0 (DESIGN §6.1 ``belief_start``)."""
    sc = ctx.scenario
    if sc.belief_start == "gnss":
        return ctx.fix[None, :] + sc.sigma_fix_m * noise.fix_n
    return np.tile(ctx.believed, (noise.draws, 1))


def horizon(ctx: ReturnContext, retrace: bool) -> int:
    """Steps one element may fly at ``ctx``: a retrace the forward steps, a straight-line return T_max/Δt + glide."""
    return ctx.rec.steps if retrace else ctx.steps_straight


def work(jobs: Sequence[Job], draws: int) -> int:
    """Element-steps [1] flying ``jobs`` on ``draws`` draws costs at most: each element (job × draw ×
    cell) for its whole :func:`horizon`."""
    return int(sum(job.repeat * draws * horizon(job.ctx, job.policy.retrace) for job in jobs))


def engine_for(element_steps: int, engine: str = "auto"):
    """The kernel to fly a batch of ``element_steps`` on: the compiled one (``kernel.compiled()``) or
    the interpreted one (the module ``kernel`` itself). ``auto``: interpreted only while this process
    has not loaded numba and its interpreted batches stay within INTERPRET_MAX_ELEMENT_STEPS in all (a
    process of many small batches compiles once instead); the numbers are the same either way."""
    global _interpreted
    if engine not in ("auto", "compiled", "interpreted"):
        raise ValueError(f"engine must be auto, compiled or interpreted, got {engine!r}")
    if engine == "auto" and not K.is_compiled():
        with _interpreted_lock:
            small = _interpreted + element_steps <= INTERPRET_MAX_ELEMENT_STEPS
            if small:
                _interpreted += element_steps
        engine = "interpreted" if small else "compiled"
    return K if engine == "interpreted" else K.compiled()


def simulate_jobs(jobs: Sequence[Job], *, draws: int, seed: int, noise: Noise | None = None,
                  charged: bool = False, engine: str = "auto") -> list[SimOutput]:
    """Fly every job on the same ``draws`` draws of ``seed``; one :class:`SimOutput` per job, in order.

    All contexts must share the return step Δt. ``noise`` reuses the random numbers of an
    earlier call with the same seed and draws. The work (:func:`work`) is charged to the budget
    first, before any array is allocated, unless the caller did it for a larger whole (``charged``).
    ``engine``: see :func:`engine_for`.
    """
    if not jobs:
        return []
    cost = work(jobs, draws)  # [element-steps] charged here (unless the caller did) and sizing the engine
    if not charged:
        budget.charge(cost)
    noise = noise if noise is not None and (noise.seed, noise.draws) == (seed, draws) else Noise(seed, draws)
    ctx_index: dict[int, int] = {}
    contexts: list[ReturnContext] = []
    for job in jobs:
        if id(job.ctx) not in ctx_index:
            ctx_index[id(job.ctx)] = len(contexts)
            contexts.append(job.ctx)
    dts = {c.dt for c in contexts}
    if len(dts) != 1:
        raise ValueError(f"one batch needs one return step, got {sorted(dts)}")
    n_ctx = len(contexts)
    cf = np.empty((n_ctx, K.N_CF))
    ci = np.empty((n_ctx, K.N_CI), dtype=np.int64)
    cd = np.empty((n_ctx, draws, K.N_CD))
    fwd_v, fwd_a, fwd_up, bases = [], [], [], []
    off_f = off_up = off_h = 0
    belief0 = np.empty((n_ctx, draws, 2))
    for c, ctx in enumerate(contexts):
        rowf, rowi = _context_rows(ctx)
        rowi[K.CI_OFF_F], rowi[K.CI_OFF_UP], rowi[K.CI_OFF_H] = off_f, off_up, off_h
        cf[c], ci[c] = rowf, rowi
        cd[c] = _per_draw(ctx, noise)
        belief0[c] = believed_start(ctx, noise)
        fwd_v.append(ctx.v_f)
        fwd_a.append(ctx.a_f)
        fwd_up.append(ctx.rec.up)
        bases.append(ctx.wind_base)
        off_f += ctx.rec.steps
        off_up += ctx.rec.up.size
        off_h += ctx.wind_base.shape[0]
    fwd_v, fwd_a = np.ascontiguousarray(np.concatenate(fwd_v)), np.ascontiguousarray(np.concatenate(fwd_a))
    fwd_up, wind_base = np.concatenate(fwd_up), np.ascontiguousarray(np.concatenate(bases))

    n_jobs = len(jobs)
    ji = np.zeros((n_jobs, K.N_JI), dtype=np.int64)
    jf = np.zeros((n_jobs, K.N_JF))
    sizes = [job.repeat * draws for job in jobs]
    n_el = int(sum(sizes))
    el_job = np.repeat(np.arange(n_jobs), sizes)
    el_draw = np.concatenate([np.tile(np.arange(draws), job.repeat) for job in jobs])
    el_alpha, el_beta = np.zeros(n_el), np.zeros(n_el)
    el_route = np.full(n_el, -1, dtype=np.int64)
    el_wind = np.full(n_el, -1, dtype=np.int64)
    starts = np.concatenate(([0], np.cumsum(sizes)))
    n_routes = n_wind = 0
    longest = 1  # [steps] the longest element's horizon: the route and recorded-wind arrays' length
    for j, job in enumerate(jobs):
        c = ctx_index[id(job.ctx)]
        ji[j] = (c, job.policy.code, int(getattr(job.policy, "sign", "plus") == "plus"))
        for key, value in job.policy.job_floats().items():
            jf[j, {"eps": K.JF_EPS, "clip": K.JF_CLIP, "lcn": K.JF_LCN, "lin": K.JF_LIN,
                   "lce": K.JF_LCE, "lie": K.JF_LIE}[key]] = value
        a, b = job.policy.alpha_beta()
        sl = slice(starts[j], starts[j + 1])
        el_alpha[sl] = np.broadcast_to(np.asarray(a, dtype=float), (sizes[j],))
        el_beta[sl] = np.broadcast_to(np.asarray(b, dtype=float), (sizes[j],))
        longest = max(longest, horizon(job.ctx, job.policy.retrace))
        if job.route:
            el_route[starts[j]] = n_routes
            n_routes += 1
        if job.record_wind:
            el_wind[sl] = np.arange(n_wind, n_wind + sizes[j])
            n_wind += sizes[j]

    # initial state
    c_el = ji[el_job, K.JI_CTX]
    m_el = ji[el_job, K.JI_METHOD]
    fs = np.zeros((n_el, K.N_FS))
    ist = np.zeros((n_el, K.N_IS), dtype=np.int64)
    starts_true = np.array([c.rec.true_start for c in contexts], dtype=float)
    fs[:, K.S_PN], fs[:, K.S_PE] = starts_true[c_el, 0], starts_true[c_el, 1]
    vlast = np.array([c.v_f[-1] for c in contexts])
    fs[:, K.S_VPN], fs[:, K.S_VPE] = vlast[c_el, 0], vlast[c_el, 1]
    fs[:, K.S_UP] = np.array([float(c.rec.up[-1]) for c in contexts])[c_el]
    bel = belief0[c_el, el_draw]
    fs[:, K.S_BN], fs[:, K.S_BE] = bel[:, 0], bel[:, 1]
    wh = cd[c_el, el_draw][:, [K.CD_WH_N, K.CD_WH_E]]
    fs[:, K.S_WEN], fs[:, K.S_WEE] = wh[:, 0], wh[:, 1]
    hold = (m_el == K.TRIANGLE) | (m_el == K.FLOW)  # their "last command" starts as the hold −ŵ
    fs[hold, K.S_LN], fs[hold, K.S_LE] = 0.0 - wh[hold, 0], 0.0 - wh[hold, 1]
    # flow's model of its own air velocity starts at the one it flew at the loss, v − ŵ
    fs[:, K.S_AMN], fs[:, K.S_AME] = fs[:, K.S_VPN] - wh[:, 0], fs[:, K.S_VPE] - wh[:, 1]
    dist0 = np.hypot(bel[:, 0], bel[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        fs[:, K.S_DIRN] = np.where(dist0 > 0, -bel[:, 0] / dist0, 0.0)
        fs[:, K.S_DIRE] = np.where(dist0 > 0, -bel[:, 1] / dist0, 0.0)
    fs[:, K.S_DUR] = dist0 / cf[c_el, K.C_CRUISE]
    fs[:, K.S_TDONE] = np.nan
    overlapped = (ci[c_el, K.CI_OVERLAP] == 1) | (m_el == K.FLOW)
    ist[:, K.I_PHASE] = np.where((m_el <= K.RETRACE_MAX) | overlapped, K.CRUISE, K.CLIMB)
    ist[:, K.I_ACTIVE] = 1
    route = K.empty_route(n_routes, longest)
    for j, job in enumerate(jobs):
        slot = el_route[starts[j]]
        if slot >= 0:
            route[slot, 0] = (0.0, *job.ctx.rec.true_start, float(job.ctx.rec.up[-1]))
    ist[el_route >= 0, K.I_ROUTE_N] = 1
    wind_rec = np.zeros((max(n_wind, 1), longest if n_wind else 1, 2))
    flow = bool(np.any(m_el == K.FLOW))

    n_chunk = 0
    active = n_el
    kernel = engine_for(cost, engine)
    parallel = kernel is not K and n_el >= PARALLEL_MIN_ELEMENTS and _parallel_lock.acquire(blocking=False)
    if parallel:  # draw by draw, every job in turn: each core's block holds the same mix of jobs
        order = np.lexsort((el_job, el_draw)).astype(np.int64)
        advance = lambda *a: kernel.advance_parallel(order, *a)  # noqa: E731
    else:
        advance = kernel.advance
    try:
        while active and n_chunk * CHUNK < longest:
            budget.check()  # a run past its deadline stops here, within a chunk of steps
            g_u, gust_n, sens_n, flow_n = noise.chunk(n_chunk, flow=flow)
            if flow_n is None:
                flow_n = sens_n  # never read: no flow element in the batch
            k0 = n_chunk * CHUNK
            active = advance(k0, k0 + CHUNK, cf, ci, cd, fwd_v, fwd_a, fwd_up, wind_base, ji, jf, el_job, el_draw,
                             el_alpha, el_beta, el_route, el_wind, fs, ist, g_u, gust_n, sens_n, flow_n, route,
                             wind_rec)
            n_chunk += 1
    finally:
        if parallel:
            _parallel_lock.release()

    outputs = []
    dt = contexts[0].dt
    for j, job in enumerate(jobs):
        sl = slice(starts[j], starts[j + 1])
        executed = ist[sl, K.I_EXEC]
        t_done = fs[sl, K.S_TDONE]
        out = SimOutput(
            landing=fs[sl, [K.S_PN, K.S_PE]].copy(),
            finished=ist[sl, K.I_FINISHED] == 1,
            return_time=np.where(np.isnan(t_done), executed * dt, t_done),
            path_length=fs[sl, K.S_PATH].copy(),
            clipped=ist[sl, K.I_CLIPPED] == 1,
            recorded_share=np.where(executed > 0, ist[sl, K.I_REC] / np.maximum(executed, 1), 0.0),
            steps=executed.copy(),
        )
        slot = el_route[starts[j]]
        if slot >= 0:
            n = int(ist[starts[j], K.I_ROUTE_N])
            r = route[slot, :n]
            out.route = {"t": r[:, 0].copy(), "north": r[:, 1].copy(), "east": r[:, 2].copy(), "up": r[:, 3].copy()}
        if job.record_wind:
            w0 = int(el_wind[starts[j]])
            steps = int(executed.max()) if executed.size else 0
            out.wind = wind_rec[w0:w0 + sizes[j], :steps].transpose(1, 0, 2).copy()
        outputs.append(out)
    return outputs


def simulate(policy: Policy, ctx: ReturnContext, *, draws: int, seed: int, repeat: int = 1,
             record_wind: bool = False, noise: Noise | None = None, charged: bool = False) -> SimOutput:
    """Fly one ``policy`` at one instant over ``draws`` draws (× ``repeat`` cells sharing them)."""
    policy.configure(ctx)
    return simulate_jobs([Job(policy, ctx, repeat=repeat, record_wind=record_wind)], draws=draws, seed=seed,
                         noise=noise, charged=charged)[0]
