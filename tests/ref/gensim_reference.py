"""Reference equivalence with gensim's HdpModel (which ports Wang's code).

For random category parameters and views, gensim's own doc_e_step, its
LDA-conversion score (evaluate_test_corpus) and its update (update_chunk) run
unmodified, with a negative var_converge so that both sides run exactly 100
E-step iterations (their stopping tests read different bounds, see estep.c); their results are read from gensim's state and, for the E-step's
variational parameters, from doc_e_step's locals as it returns (a profile
hook). tests/ref/estep_driver runs this library on the same numbers.

Names: this library's K (max_topics) is gensim's T, its T is gensim's K.
"""
import subprocess
import sys

import numpy as np
from gensim.corpora import Dictionary
from gensim.models import hdpmodel

DRIVER = "build/tests/ref/estep_driver"
RTOL = 1e-6
TRIALS = 25


def fmt(xs):
    return " ".join(repr(float(x)) for x in np.ravel(xs))


def random_case(rng, trial):
    K, T, V = int(rng.integers(8, 30)), int(rng.integers(2, 8)), int(rng.integers(20, 120))
    T = min(T, K)
    N = int(rng.integers(3, min(V, 60)))
    eta, alpha, gamma = 0.01, float(rng.uniform(0.3, 3)), float(rng.uniform(0.3, 3))
    lam_scale = float(rng.choice([0.05, 1.0, 20.0]))
    lam = rng.gamma(0.5, 1.0, (K, V)) * lam_scale  # lambda - eta, as gensim stores it
    ss = rng.uniform(0, 30, K) * (trial % 3 != 0)
    ids = np.sort(rng.choice(V, N, replace=False))
    counts = rng.integers(1, 12, N).astype(float)
    return dict(K=K, T=T, V=V, N=N, eta=eta, alpha=alpha, gamma=gamma, lam=lam, ss=ss,
                ids=ids, counts=counts, tau0=float(rng.uniform(1, 64)), kappa=float(rng.uniform(0.55, 1)),
                updates=int(rng.integers(0, 20)), scale=float(rng.integers(1, 15)))


def run_driver(c):
    text = "%d %d %d %r %r %r %r %r %r %d %d %r %d\n" % (
        c["K"], c["T"], c["V"], c["alpha"], c["gamma"], c["eta"], c["tau0"], c["kappa"],
        -1.0, 100, c["updates"], c["scale"], c["N"])
    text += " ".join(str(i) for i in c["ids"]) + "\n" + fmt(c["counts"]) + "\n"
    text += fmt(c["lam"]) + "\n" + fmt(c["lam"].sum(1)) + "\n" + fmt(c["ss"]) + "\n"
    out = subprocess.run([DRIVER], input=text, capture_output=True, text=True, check=True).stdout.split("\n")
    K, N, V = c["K"], c["N"], c["V"]
    head = out[0].split()
    nums = lambda line: np.array([float(x) for x in line.split()])
    return dict(bound=float(head[0]), gensim_bound=float(head[1]), iters=int(head[2]),
                ss_sticks=nums(out[1]), ss_lambda=nums(out[2]).reshape(K, N), score=float(out[3]),
                lam=nums(out[4]).reshape(K, V), lam_sum=nums(out[5]), stick_ss=nums(out[6]))


def gensim_model(c):
    d = Dictionary([[str(w) for w in range(c["V"])]])
    h = hdpmodel.HdpModel(corpus=None, id2word=d, T=c["K"], K=c["T"], alpha=c["alpha"], gamma=c["gamma"],
                          eta=c["eta"], kappa=c["kappa"], tau=c["tau0"], var_converge=-1.0, random_state=1)
    h.m_lambda = c["lam"].copy()
    h.m_lambda_sum = c["lam"].sum(1)
    h.m_varphi_ss = c["ss"].copy()
    h.m_var_sticks[0] = c["ss"][:-1] + 1.0
    h.m_var_sticks[1] = np.flipud(np.cumsum(np.flipud(c["ss"][1:]))) + c["gamma"]
    h.m_updatect = c["updates"]
    h.m_r = [0.0] * (c["updates"] + 1)  # no lazy rescaling pending
    h.m_D = c["scale"]
    return h


def gensim_estep(c):
    """Runs gensim's update_chunk on the view; returns doc_e_step's locals and the new state."""
    h = gensim_model(c)
    doc = list(zip(c["ids"].tolist(), c["counts"].tolist()))
    score = h.evaluate_test_corpus([doc])
    seen = {}

    def hook(frame, event, arg):
        if event == "return" and frame.f_code is hdpmodel.HdpModel.doc_e_step.__code__:
            seen.update(frame.f_locals)
            seen["returned"] = arg

    sys.setprofile(hook)
    try:
        h.update_chunk([doc])
    finally:
        sys.setprofile(None)
    h.update_expectations()
    return h, seen, score


def close(a, b):
    return np.allclose(a, b, rtol=RTOL, atol=1e-12)


def report(name, ok, detail=""):
    print(("PASS %s" % name) if ok else ("FAIL %s: %s" % (name, detail)))
    return ok


def main():
    rng = np.random.default_rng(20261213)
    bad = {"estep_bound": [], "estep_params": [], "lda_score": [], "mstep": []}
    for trial in range(TRIALS):
        c = random_case(rng, trial)
        ours = run_driver(c)
        h, g, score = gensim_estep(c)
        var_phi, phi = g["var_phi"], g["phi"]  # gensim: var_phi [T_doc][K], phi [N][T_doc]
        ss_sticks = var_phi.sum(0)
        ss_lambda = var_phi.T @ (phi.T * c["counts"])
        if abs(ours["gensim_bound"] - g["returned"]) > RTOL * abs(g["returned"]):
            bad["estep_bound"].append((trial, ours["gensim_bound"], g["returned"]))
        if not (close(ours["ss_sticks"], ss_sticks) and close(ours["ss_lambda"], ss_lambda)):
            bad["estep_params"].append((trial, np.max(np.abs(ours["ss_lambda"] - ss_lambda))))
        if abs(ours["score"] - score) > RTOL * abs(score):
            bad["lda_score"].append((trial, ours["score"], score))
        if not (close(ours["lam"], h.m_lambda) and close(ours["lam_sum"], h.m_lambda_sum)
                and close(ours["stick_ss"], h.m_varphi_ss)):
            bad["mstep"].append((trial, np.max(np.abs(ours["lam"] - h.m_lambda))))
    ok = report("estep_bound_equals_gensim_doc_e_step", not bad["estep_bound"], bad["estep_bound"][:3])
    ok &= report("estep_variational_parameters_equal_gensim", not bad["estep_params"], bad["estep_params"][:3])
    ok &= report("ask_score_equals_gensim_lda_conversion", not bad["lda_score"], bad["lda_score"][:3])
    ok &= report("mstep_equals_gensim_update_chunk_with_scale_c", not bad["mstep"], bad["mstep"][:3])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
