"""Reference values for the road sOC estimators (driven by tests/ref_road.rs).

Usage: python ref_road.py IN.json OUT.json
IN: {"ar": [...], "segments": [[...], ...], "truncnorm": {name: {"x": [...], "lo": a|null, "hi": b|null}},
     "expon": {name: [...]}}
OUT: statsmodels AutoReg(lags=1, trend='c') and yule_walker(order=1, method='mle' and 'adjusted') on "ar", pooled OLS
(statsmodels OLS on stacked within-segment pairs) and pooled Yule-Walker moments on "segments", the
maximum-likelihood truncated normal (scipy truncnorm.logpdf minimised by Nelder-Mead then BFGS) of each
named sample, and expon.fit(x, floc=0) on each named sample.
"""
import json
import sys

try:
    import numpy as np
    import scipy.stats as st
    from scipy.optimize import minimize
    import statsmodels.api as sm
    from statsmodels.regression.linear_model import yule_walker
    from statsmodels.tsa.ar_model import AutoReg
except ImportError as e:  # a missing module must fail the driving test clearly
    sys.stderr.write(f"ref_road.py: missing python module: {e.name}; install numpy scipy statsmodels "
                     f"(e.g. /work/scratch/venv/bin/pip install numpy scipy statsmodels)\n")
    sys.exit(3)


def main():
    with open(sys.argv[1]) as f:
        d = json.load(f)
    out = {}
    x = np.asarray(d["ar"], dtype=float)
    r = AutoReg(x, lags=1, trend="c").fit()
    out["autoreg"] = {"c": float(r.params[0]), "phi": float(r.params[1]), "sigma2": float(r.sigma2)}
    rho, sigma = yule_walker(x, order=1, method="mle")
    out["yule_walker"] = {"phi": float(rho[0]), "sigma": float(sigma)}
    rho, sigma = yule_walker(x, order=1, method="adjusted")
    out["yule_walker_adjusted"] = {"phi": float(rho[0]), "sigma": float(sigma)}
    xs, ys = [], []
    for s in d["segments"]:
        s = np.asarray(s, dtype=float)
        if len(s) >= 2:
            xs.append(s[:-1])
            ys.append(s[1:])
    X = sm.add_constant(np.concatenate(xs))
    y = np.concatenate(ys)
    o = sm.OLS(y, X).fit()
    out["pooled_ols"] = {"c": float(o.params[0]), "phi": float(o.params[1]), "sigma2": float(o.ssr / o.nobs)}
    allc = np.concatenate([np.asarray(s, dtype=float) for s in d["segments"]])
    m = allc.mean()
    r0 = ((allc - m) ** 2).sum() / len(allc)
    pairs = sum(len(s) - 1 for s in d["segments"])
    r1 = sum(((np.asarray(s, dtype=float)[:-1] - m) * (np.asarray(s, dtype=float)[1:] - m)).sum() for s in d["segments"]) / pairs
    out["pooled_yw"] = {"phi": float(r1 / r0), "variance": float(r0), "mean": float(m)}
    out["truncnorm"] = {}
    for k, v in d["truncnorm"].items():
        x = np.asarray(v["x"], dtype=float)
        lo = -np.inf if v["lo"] is None else v["lo"]
        hi = np.inf if v["hi"] is None else v["hi"]

        def nll(p):
            s = np.exp(p[1])
            return -st.truncnorm.logpdf(x, (lo - p[0]) / s, (hi - p[0]) / s, p[0], s).sum()

        r = minimize(nll, [x.mean(), np.log(x.std())], method="Nelder-Mead", options=dict(xatol=1e-12, fatol=1e-14, maxiter=20000))
        r = minimize(nll, r.x, method="BFGS", options=dict(gtol=1e-10))
        out["truncnorm"][k] = {"mu": float(r.x[0]), "sigma": float(np.exp(r.x[1])), "loglik": float(-r.fun)}
    out["expon"] = {}
    for k, v in d["expon"].items():
        loc, scale = st.expon.fit(np.asarray(v, dtype=float), floc=0)
        out["expon"][k] = {"loc": float(loc), "scale": float(scale)}
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
