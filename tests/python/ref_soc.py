"""Reference fits of whole weather and traffic sOCs for tests/it/soc_real_data.rs (statsmodels, scipy).

Usage: python ref_soc.py IN_DIR   (reads IN_DIR/cases.json, writes IN_DIR/results.json)
Each case gives a record's raw series (null = missing) with its months; the per-season pieces are made
here from the documented rules (seasons DJF/MAM/JJA/SON of the local month; runs of consecutive samples
of one season; within them, runs of finite values), then fitted with statsmodels OLS / VAR algebra and
scipy. Exits non-zero when a module is missing, so the Rust test fails instead of skipping.
"""
import math
import sys
import warnings

try:
    import numpy as np
    import scipy.optimize
    import scipy.stats
    from statsmodels.regression.linear_model import OLS
except ImportError as e:  # pragma: no cover
    sys.stderr.write(f"ref_soc.py: missing python module: {e}. Install tests/python/requirements.txt and set OPCYCLE_PYTHON.\n")
    sys.exit(3)

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from ref_weather import arima, rgamma, serve, tgamma  # noqa: E402  (the same ARIMA reference as estimate_reference.rs)

warnings.simplefilter("ignore")

W_D = 2 * math.pi / 24.0  # rad per hour
W_Y = 2 * math.pi / 365.0  # rad per day


def arr(v):
    return np.array([np.nan if x is None else x for x in v], dtype=float)


def season_of(month):
    return {12: 0, 1: 0, 2: 0, 3: 1, 4: 1, 5: 1, 6: 2, 7: 2, 8: 2}.get(month, 3)


def season_runs(seasons):
    """(season, start, end) of the maximal runs of consecutive samples of one season."""
    out = []
    for i, s in enumerate(seasons):
        if out and out[-1][0] == s:
            out[-1][2] = i + 1
        else:
            out.append([s, i, i + 1])
    return out


def finite_runs(x, start, end, min_len):
    out, a = [], None
    for i in range(start, end + 1):
        ok = i < end and np.isfinite(x[i])
        if ok and a is None:
            a = i
        if not ok and a is not None:
            if i - a >= min_len:
                out.append((a, i))
            a = None
    return out


def harmonic(s, c):
    return {"amplitude": math.hypot(s, c), "phase_rad": math.atan2(c, s)}


def sinusoids(t_h, x, annual):
    ok = np.isfinite(x)
    t = t_h[ok]
    ud = W_D * np.mod(t, 24.0)
    cols = [np.ones_like(t), np.sin(ud), np.cos(ud)]
    if annual:
        uy = W_Y * np.floor(t / 24.0)
        cols += [np.sin(uy), np.cos(uy)]
    b = OLS(x[ok], np.column_stack(cols)).fit().params
    out = {"mean": b[0], "daily": harmonic(b[1], b[2]), "n": int(ok.sum())}
    if annual:
        out["annual"] = harmonic(b[3], b[4])
    # Residual at every sample (NaN stays NaN).
    ud = W_D * np.mod(t_h, 24.0)
    det = b[0] + b[1] * np.sin(ud) + b[2] * np.cos(ud)
    if annual:
        uy = W_Y * np.floor(t_h / 24.0)
        det = det + b[3] * np.sin(uy) + b[4] * np.cos(uy)
    return out, x - det


def ar1_pooled(x, pieces):
    """OLS of x_t on (1, x_{t-1}) over the pairs inside each (start, end) piece (statsmodels OLS)."""
    ys = [x[a + 1:b] for a, b in pieces if b - a >= 2]
    xs = [x[a:b - 1] for a, b in pieces if b - a >= 2]
    if not ys:
        return None
    y, l1 = np.concatenate(ys), np.concatenate(xs)
    r = OLS(y, np.column_stack([np.ones_like(y), l1])).fit()
    # n as opcycle counts it: every sample of the pieces, the first of each (a lag only) included.
    return {"c": r.params[0], "phi": r.params[1], "sigma2": r.ssr / r.nobs, "n": sum(b - a for a, b in pieces if b - a >= 2)}


def sinusoid_ar1(case):
    """Temperature / humidity: mean + daily + annual harmonics over the whole record, AR(1) of the
    residual per season on its finite runs of at least min_run samples."""
    t_h, x = np.array(case["t_h"], dtype=float), arr(case["x"])
    det, resid = sinusoids(t_h, x, True)
    runs = season_runs([season_of(m) for m in case["month"]])
    res = []
    for s in range(4):
        pieces = [p for (rs, a, b) in runs if rs == s for p in finite_runs(resid, a, b, case["min_run"])]
        res.append(ar1_pooled(resid, pieces))
    return {"deterministic": det, "residual": res}


def precipitation(case):
    """Dry/wet chain counts (both steps observed, inside a season run) and the gamma MLE of the season's
    wet amounts left-truncated at the wet threshold (as the estimator fits and synth samples it: scipy
    logpdf - logsf(threshold), the same maximiser as ref_weather.tgamma), per season; for a record rounded
    to `resolution` (> 0) the interval-censored likelihood of ref_weather.rgamma."""
    x, thr = arr(case["x"]), case["wet_threshold_mm"]
    runs = season_runs([season_of(m) for m in case["month"]])
    out = []
    for s in range(4):
        f = [[0, 0], [0, 0]]
        wet = []
        for rs, a, b in runs:
            if rs != s:
                continue
            for i in range(a, b):
                if np.isfinite(x[i]) and x[i] > 0 and x[i] >= thr:
                    wet.append(x[i])
                if i + 1 < b and np.isfinite(x[i]) and np.isfinite(x[i + 1]):
                    f[int(x[i] > 0 and x[i] >= thr)][int(x[i + 1] > 0 and x[i + 1] >= thr)] += 1
        if case["resolution"] > 0:
            t = rgamma({"x": wet, "lower": thr, "resolution": case["resolution"], "ours": case["ours"][s]})
        else:
            t = tgamma({"x": wet, "lower": thr, "ours": case["ours"][s]})
        shape, scale = t["shape"], 1.0 / t["rate"]
        out.append({"f": f, "p_h11": f[0][0] / (f[0][0] + f[0][1]), "p_h22": f[1][1] / (f[1][0] + f[1][1]),
                    "shape": shape, "scale": scale, "n_wet": len(wet), "lower": t.get("lower", thr),
                    "se_shape": t.get("se_shape"), "se_rate": t.get("se_rate")})
    return out


def wrap(a):
    r = np.mod(a + 180.0, 360.0) - 180.0
    return np.where(r == -180.0, 180.0, r)


def wind(case):
    """Per season: mean resultant direction of the non-calm hours, the VAR variables of the sOC's
    representation (`Components`, the default: the wind vector (u, v) = V (sin d, cos d), calm = 0;
    or speed and the direction relative to the mean, calm = 0), and the VAR(p) at the sOC's order by OLS
    on the pooled finite runs of at least maxlags + 2 samples (no row spans a gap): intercept, coefs,
    sigma_u = U'U / (m - kp - 1)."""
    v, d = arr(case["speed"]), arr(case["dir"])
    runs = season_runs([season_of(m) for m in case["month"]])
    out = []
    for s in range(4):
        idx = np.array([i for (rs, a, b) in runs if rs == s for i in range(a, b)])
        ok = np.isfinite(d[idx]) & ~(v[idx] <= 0)
        ang = np.radians(d[idx][ok])
        mean_dir = math.degrees(math.atan2(np.sin(ang).sum(), np.cos(ang).sum())) % 360.0
        calm = v == 0.0
        if case["representation"] == "Components":
            r = np.radians(d)
            first = np.where(calm, 0.0, v * np.sin(r))
            rel = np.where(calm, 0.0, v * np.cos(r))
        else:
            first = v
            rel = np.where(calm, 0.0, wrap(d - mean_dir))
            rel = np.where(np.isfinite(v), rel, np.nan)
        both = np.where(np.isfinite(rel), first, np.nan)
        p, k = case["p"][s], 2
        pieces = [q for (rs, a, b) in runs if rs == s for q in finite_runs(both, a, b, case["maxlags"] + 2)]
        ys, xs = [], []
        for a, b in pieces:
            z = np.column_stack([first[a:b], rel[a:b]])
            for t in range(p, b - a):
                ys.append(z[t])
                xs.append(np.concatenate([[1.0]] + [z[t - j - 1] for j in range(p)]))
        y, x = np.array(ys), np.array(xs)
        beta = np.linalg.lstsq(x, y, rcond=None)[0]
        u = y - x @ beta
        m = len(y)
        out.append({"mean_direction_deg": mean_dir, "intercept": beta[0].tolist(),
                    "coefs": [beta[1 + j * k:1 + (j + 1) * k].T.tolist() for j in range(p)],
                    "sigma_u": (u.T @ u / (m - k * p - 1)).tolist(), "m": m})
    return out


def _v_greenshields(k, vf, kj):
    return np.maximum(vf * (1.0 - k / kj), 0.0)


def _v_greenberg(k, vc, kj, vmax):
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(k > 0, vc * np.log(kj / np.where(k > 0, k, 1.0)), np.inf)
    return np.maximum(np.minimum(v, vmax), 0.0)


def _v_underwood(k, vf, kc):
    return vf * np.exp(-np.maximum(k, 0.0) / kc)


def _v_triangular(k, vf, w, kj):
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(k > 0, w * (kj / np.where(k > 0, k, 1.0) - 1.0), np.inf)
    return np.maximum(np.minimum(v, vf), 0.0)


def _breakpoint_start(k, v, reg):
    """Start for the kinked diagrams, made here: numpy lstsq of both speeds at 60 breakpoints (density
    quantiles 5 %..95 %); the best one's (speed1, speed2, breakpoint)."""
    best = None
    for kb in np.quantile(k[k > 0], np.linspace(0.05, 0.95, 60)):
        x = reg(k, kb)
        beta, *_ = np.linalg.lstsq(x, v, rcond=None)
        rss = float(((v - x @ beta) ** 2).sum())
        if best is None or rss < best[0]:
            best = (rss, beta[0], beta[1], kb)
    return best[1:]


def diagrams(k, v):
    """Every fundamental diagram on the same speed-density samples: Greenshields by statsmodels OLS, the
    others by scipy.optimize.curve_fit (Levenberg-Marquardt, tolerances 1e-15), each from a start made
    here, independently of opcycle. RSS of the diagrams as used (speeds clipped at 0)."""
    ok = np.isfinite(k) & np.isfinite(v)
    k, v = k[ok], v[ok]
    tol = dict(ftol=1e-15, xtol=1e-15, gtol=1e-15, maxfev=20000)
    out = {}
    # Greenshields is the OLS of speed on density (eq. 2.39, as the statsmodels reference above); its
    # RSS is that of the diagram the dOC uses, clipped at 0 beyond k_j.
    r = OLS(v, np.column_stack([np.ones(len(k)), k])).fit()
    p = np.array([r.params[0], -r.params[0] / r.params[1]])
    out["greenshields"] = (p, _v_greenshields(k, *p))
    pos = v > 0
    b = np.polyfit(k[pos], np.log(v[pos]), 1)
    p, _ = scipy.optimize.curve_fit(_v_underwood, k, v, p0=[math.exp(b[1]), -1.0 / b[0]], **tol)
    out["underwood"] = (p, _v_underwood(k, *p))
    reg = lambda k, kb: np.column_stack([np.ones_like(k), np.where(k > kb, np.log(kb / np.where(k > 0, k, 1.0)), 0.0)])  # noqa: E731
    vmax, vc, kb = _breakpoint_start(k, v, reg)
    p, _ = scipy.optimize.curve_fit(_v_greenberg, k, v, p0=[vc, kb * math.exp(vmax / vc), vmax], **tol)
    out["greenberg"] = (p, _v_greenberg(k, *p))
    reg = lambda k, kb: np.column_stack([np.where(k > kb, kb / np.where(k > 0, k, 1.0), 1.0), np.where(k > kb, kb / np.where(k > 0, k, 1.0) - 1.0, 0.0)])  # noqa: E731
    vf, w, kb = _breakpoint_start(k, v, reg)
    p, _ = scipy.optimize.curve_fit(_v_triangular, k, v, p0=[vf, w, kb * (vf + w) / w], **tol)
    out["triangular"] = (p, _v_triangular(k, *p))
    n = len(k)
    res = {}
    for name, (p, fit) in out.items():
        rss = float(((v - fit) ** 2).sum())
        res[name] = {"params": [float(x) for x in p], "rss": rss, "aic": n * math.log(rss / n) + 2 * (len(p) + 1), "n": n}
    return res


def traffic(case):
    """Greenshields (OLS of speed on density) and, per season, the density's mean + daily harmonic with
    the AR(1) of its residual on runs broken at gaps and at time steps other than step_h."""
    t_h, k, v = np.array(case["t_h"], dtype=float), arr(case["density"]), arr(case["speed"])
    ok = np.isfinite(k) & np.isfinite(v)
    r = OLS(v[ok], np.column_stack([np.ones(ok.sum()), k[ok]])).fit()
    a, b = r.params
    out = {"free_flow_speed_kmph": a, "jam_density_veh_per_km": -a / b, "speed_residual_sd_kmph": math.sqrt(r.mse_resid),
           "n": int(r.nobs), "density": [], "diagrams": diagrams(k, v)}
    seasons = [season_of(m) for m in case["month"]]
    step = case["step_h"]
    for s in range(4):
        x = np.where(np.array(seasons) == s, k, np.nan)
        det, resid = sinusoids(t_h, x, False)
        pieces, start = [], 0
        for i in range(len(resid) + 1):
            brk = i == len(resid) or not np.isfinite(resid[i]) or (i > start and abs((t_h[i] - t_h[i - 1]) - step) > 0.01 * step)
            if brk:
                if i > start + 1:
                    pieces.append((start, i))
                start = i if i < len(resid) and np.isfinite(resid[i]) else i + 1
        out["density"].append({"deterministic": det, "residual": ar1_pooled(resid, pieces)})
    return out


def arima_bse(case):
    """statsmodels' standard errors of an ARIMA at given parameters (issue 13): the observed information
    by its numerical Hessian, `filter(params, cov_type='approx').bse`, in the order [const, ar, ma, sigma2]."""
    from statsmodels.tsa.arima.model import ARIMA
    y = arr(case["y"])
    p, d, q = case["order"]
    m = ARIMA(y, order=(p, d, q), trend="c" if d == 0 else "n")
    r = m.filter(np.array(case["params"]), cov_type="approx")
    return {"bse": [float(v) for v in r.bse], "names": list(m.param_names)}


def main():
    serve({"arima_bse": arima_bse, "sinusoid_ar1": sinusoid_ar1, "precipitation": precipitation, "wind": wind, "traffic": traffic,
           "arima": arima, "diagrams": lambda c: diagrams(arr(c["density"]), arr(c["speed"]))})


if __name__ == "__main__":
    main()
