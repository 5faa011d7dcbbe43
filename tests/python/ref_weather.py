"""Reference estimates for tests/estimate_reference.rs (statsmodels 0.15, scipy).

Usage: python ref_weather.py IN_DIR   (reads IN_DIR/cases.json, writes IN_DIR/results.json)
Missing values arrive as JSON null and become NaN. Exits non-zero (with a message) when a module is
missing, so the Rust test fails instead of skipping.
"""
import json
import math
import sys
import warnings

try:
    import numpy as np
    import scipy.stats
    from statsmodels.regression.linear_model import OLS, yule_walker
    from statsmodels.tsa.ar_model import AutoReg
    from statsmodels.tsa.arima.model import ARIMA
    from statsmodels.tsa.api import VAR
    from statsmodels.tsa.stattools import adfuller
    from scipy.optimize import minimize
except ImportError as e:  # pragma: no cover
    sys.stderr.write(f"ref_weather.py: missing python module: {e}. Install numpy scipy statsmodels "
                     f"(e.g. /work/scratch/venv) and set OPCYCLE_PYTHON.\n")
    sys.exit(3)

warnings.simplefilter("ignore")


def arr(v):
    return np.array([np.nan if x is None else x for x in v], dtype=float)


def ar1(case):
    x = arr(case["x"])
    r = AutoReg(x, lags=1, trend="c").fit()
    rho, sigma = yule_walker(x, order=1, method="mle")
    return {"c": r.params[0], "phi": r.params[1], "sigma2": r.sigma2,
            "yw_phi": float(rho[0]), "yw_sigma2": float(sigma) ** 2}


def ar1seg(case):
    ys, xs = [], []
    for s in case["segments"]:
        s = arr(s)
        if len(s) >= 2:
            ys.append(s[1:])
            xs.append(s[:-1])
    y = np.concatenate(ys)
    X = np.column_stack([np.ones_like(y), np.concatenate(xs)])
    r = OLS(y, X).fit()
    return {"c": r.params[0], "phi": r.params[1], "sigma2": r.ssr / r.nobs}


def var(case):
    z = np.column_stack([arr(c) for c in case["columns"]])
    model = VAR(z)
    out = {}
    if case.get("maxlags") is not None:
        sel = model.select_order(case["maxlags"], trend="c")
        out["selected_aic"] = int(sel.aic)
        out["aics"] = [float(v) for v in sel.ics["aic"]]
    r = model.fit(maxlags=case["p"], trend="c")
    out.update({"intercept": r.intercept.tolist(), "coefs": r.coefs.tolist(),
                "sigma_u": np.asarray(r.sigma_u).tolist(), "sigma_u_mle": np.asarray(r.sigma_u_mle).tolist()})
    return out


def gamma(case):
    a, loc, scale = scipy.stats.gamma.fit(arr(case["x"]), floc=0)
    return {"shape": a, "scale": scale}


def tgamma(case):
    """Gamma left-truncated at `lower`: maximise sum logpdf(x) - n logsf(lower) (Nelder-Mead, then BFGS)."""
    x = arr(case["x"])
    tau = case["lower"]

    def nll(p):
        a, b = np.exp(p)
        return -(scipy.stats.gamma.logpdf(x, a, scale=1 / b).sum() - len(x) * scipy.stats.gamma.logsf(tau, a, scale=1 / b))

    a0, _, s0 = scipy.stats.gamma.fit(x, floc=0)
    r = minimize(nll, np.log([a0, 1 / s0]), method="Nelder-Mead",
                 options={"xatol": 1e-12, "fatol": 1e-12, "maxiter": 20000, "maxfev": 40000})
    r2 = minimize(nll, r.x, method="BFGS", options={"gtol": 1e-10})
    if r2.fun < r.fun:
        r = r2
    a, b = np.exp(r.x)
    return {"shape": float(a), "rate": float(b), "nll": float(r.fun), "nll_at_ours": float(nll(np.log(case["ours"])))}


def rgamma(case):
    """Gamma of amounts recorded in steps of r, left-truncated: each recorded x stands for the true amount
    in [max(x - r/2, lower), x + r/2), lower = max(tau, g0 - r/2) with g0 the smallest positive multiple
    of r at or above tau. Maximise sum log(F(hi) - F(lo)) - n logsf(lower) with scipy.stats.gamma.cdf /
    sf differences (sf in the upper tail), Nelder-Mead then BFGS; the observed-information s.e. from central second differences (relative
    step 1e-4) of the same log-likelihood."""
    x = arr(case["x"])
    tau, r = case["lower"], case["resolution"]
    k0 = max(1.0, math.ceil(tau / r - 1e-6))
    lower = max(tau, (k0 - 0.5) * r)
    k, n_k = np.unique(np.round(x / r).astype(np.int64), return_counts=True)
    lo = np.maximum(k * r - 0.5 * r, lower)
    hi = k * r + 0.5 * r

    def ll(a, b):
        g = scipy.stats.gamma(a, scale=1 / b)
        upper = lo > g.median()
        d = np.where(upper, g.sf(lo) - g.sf(hi), g.cdf(hi) - g.cdf(lo))
        return float((n_k * np.log(d)).sum() - len(x) * g.logsf(lower))

    def nll(p):
        a, b = np.exp(p)
        return -ll(a, b) / len(x)

    a0, _, s0 = scipy.stats.gamma.fit(x, floc=0)
    res = minimize(nll, np.log([a0, 1 / s0]), method="Nelder-Mead",
                   options={"xatol": 1e-12, "fatol": 1e-15, "maxiter": 20000, "maxfev": 40000})
    r2 = minimize(nll, res.x, method="BFGS", options={"gtol": 1e-11})
    if r2.fun < res.fun:
        res = r2
    a, b = np.exp(res.x)
    ha, hb = 1e-4 * a, 1e-4 * b
    l0 = ll(a, b)
    haa = (ll(a + ha, b) - 2 * l0 + ll(a - ha, b)) / ha**2
    hbb = (ll(a, b + hb) - 2 * l0 + ll(a, b - hb)) / hb**2
    hab = (ll(a + ha, b + hb) - ll(a + ha, b - hb) - ll(a - ha, b + hb) + ll(a - ha, b - hb)) / (4 * ha * hb)
    info = -np.array([[haa, hab], [hab, hbb]])
    se = [None, None]
    # No s.e. at the boundary shape -> 0 (as opcycle: the observed information is no covariance there).
    if a >= 1e-6 and np.all(np.linalg.eigvalsh(info) > 0):
        cov = np.linalg.inv(info)
        se = [float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))]
    ours = case["ours"]
    return {"shape": float(a), "rate": float(b), "lower": lower, "ll": l0, "ll_at_ours": ll(ours[0], ours[1]),
            "se_shape": se[0], "se_rate": se[1]}


def adf(case):
    stat, p, usedlag, nobs, crit, icbest = adfuller(arr(case["x"]), regression="c", autolag="AIC", result_object=False)
    return {"stat": stat, "pvalue": p, "usedlag": int(usedlag), "nobs": int(nobs), "crit": crit, "icbest": icbest}


def arima(case):
    y = arr(case["y"])
    p, d, q = case["order"]
    m = ARIMA(y, order=(p, d, q), trend="c" if d == 0 else "n")
    r = m.fit()
    # Tight optimiser settings: statsmodels' default L-BFGS stops early on flat likelihoods.
    kw = {"maxiter": 5000, "pgtol": 1e-12, "factr": 10.0}
    rt = m.fit(start_params=r.params, method_kwargs=dict(kw))  # fit() adds keys to the dict it is given
    # The same tight optimiser also started from opcycle's estimate: on a flat ridge the tight run from
    # statsmodels' default optimum can still stop short (issue 13: Jokioinen 2013 (2,0,1), 1.4e-5 below
    # opcycle's point). The better of the two is statsmodels' best MLE; if opcycle's point is not a maximum,
    # the run from it moves away and the parameter check fails as it should.
    rt2 = m.fit(start_params=np.array(case["ours"]), method_kwargs=dict(kw))
    if rt2.llf > rt.llf:
        rt = rt2
    return {"params": r.params.tolist(), "llf": r.llf, "names": list(m.param_names),
            "params_tight": rt.params.tolist(), "llf_tight": rt.llf,
            "loglike_at_ours": float(m.loglike(np.array(case["ours"]))),
            "converged": bool(r.mle_retvals.get("converged", True))}


def serve(fns):
    """Read IN_DIR/cases.json (IN_DIR = argv[1]), answer each case by its kind, write IN_DIR/results.json."""
    d = sys.argv[1]
    with open(f"{d}/cases.json") as f:
        cases = json.load(f)
    out = {name: fns[c["kind"]](c) for name, c in cases.items()}
    with open(f"{d}/results.json", "w") as f:
        json.dump(out, f)


def main():
    serve({"ar1": ar1, "ar1seg": ar1seg, "var": var, "gamma": gamma, "tgamma": tgamma, "rgamma": rgamma, "adf": adf, "arima": arima})


if __name__ == "__main__":
    main()
