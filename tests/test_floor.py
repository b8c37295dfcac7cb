"""The numeric region's fixed cost, cut without changing a bit: the force model's rank decided
without its SVD where it is clearly full (the pseudo-inverse computed when first asked), and the
stance's horizontal extent taken from the numbers its validation already computed."""

import pickle

import numpy as np
import pytest

import poise
from poise._conic import ForceModel, _clearly_full_rank
from poise.testing import random_stance, random_wide_stance


def _svd_rank_is_4(full):
    sv = np.linalg.svd(full, compute_uv=False)
    return int((sv > 1e-12 * sv[0]).sum()) == 4


def test_clearly_full_rank_never_contradicts_the_svd():
    # random rows, rows made nearly dependent at every scale, and zero rows: whenever the cheap
    # test says "full", the SVD test agrees (and it says "full" on well-conditioned rows)
    rng = np.random.default_rng(5)
    n_full = n_near = 0
    for n in (4, 6, 9, 12, 36):
        for _ in range(40):
            m = rng.standard_normal((4, n)) * 10.0 ** rng.uniform(-6, 6)
            if _clearly_full_rank(m):
                assert _svd_rank_is_4(m)
                n_full += 1
            for eps in (1e-2, 1e-4, 1e-8, 1e-13, 0.0):
                near = m.copy()
                near[3] = near[:3].T @ rng.standard_normal(3) + eps * rng.standard_normal(n) * np.abs(m).max()
                if _clearly_full_rank(near):
                    assert _svd_rank_is_4(near)
                else:
                    n_near += 1
            zero = m.copy()
            zero[2] = 0.0
            assert not _clearly_full_rank(zero)
    assert n_full >= 150 and n_near >= 100


def _stances():
    out = [random_wide_stance(np.random.default_rng([41, k, i]), k) for k in (3, 4, 8, 12) for i in range(10)]
    out += [random_stance(np.random.default_rng([42, i]), k=4) for i in range(5)]
    # on one vertical line (the vertical torque's row vanishes: rank 3), nearly collinear, far away
    out.append(poise.Contacts([[0, 0, 0], [0, 0, 0.5], [0, 0, 1.0]], [[1, 0, 0.2], [0, 1, 0.2], [-1, -1, 0.3]], mu=0.5))
    out.append(poise.Contacts([[0, 0, 0], [1, 1e-9, 0], [2, 0, 0], [0.5, -1e-9, 0.0]], [[0, 0, 1]] * 4, mu=0.5))
    out.append(poise.Contacts(np.array([[0, 0, 0], [0.3, 0, 0.01], [0.1, 0.2, 0]]) + 500.0, [[0, 0, 1]] * 3, mu=0.4))
    return out


def test_force_model_rank_and_pseudo_inverse_are_the_svds():
    # the model's rank, balance rows and (lazy) pseudo-inverse against the eager SVD route, bit for bit
    n_lazy = n_svd = 0
    for c in _stances():
        model = ForceModel(c)
        full = np.vstack([model.force_rows, model.torque_rows[2:3]])
        u, sv, vt = np.linalg.svd(full, full_matrices=False)
        rank = int((sv > 1e-12 * sv[0]).sum())
        lazy = model._pinv is None
        n_lazy += lazy
        n_svd += not lazy
        assert model.n_balance == rank and model.full_rank == (rank == 4)
        if rank == 4:
            assert model.balance.tobytes() == full.tobytes()
            assert model.balance_pinv.tobytes() == ((vt.T / sv) @ u.T).tobytes()
        else:
            assert not lazy
            assert model.balance_pinv.tobytes() == (vt[:rank].T / sv[:rank]).tobytes()
        assert model.balance_pinv is model.balance_pinv  # (computed once)
    assert n_lazy >= 40 and n_svd >= 1


def test_scale_is_the_horizontal_extent():
    stances = _stances() + [poise.Contacts([[0.2, 0.1, 0.0]], [[0, 0, 1]], mu=0.5),
                            poise.Contacts([[0, 0, 0], [0, 0, 1.0]], [[0, 0, 1], [1, 0, 1]], mu=0.5)]
    for c in stances:
        ext = float(np.ptp(c.points[:, :2], axis=0).max()) if c.k > 1 else 0.0
        assert c.scale == (ext if ext > 0 else 1.0)
    # an instance without the stored extent (unpickled from an older version) computes it
    c = stances[0]
    state = dict(c.__dict__)
    state.pop("_extent_xy")
    old = object.__new__(type(c))
    old.__dict__.update(state)
    assert old.scale == c.scale
    assert pickle.loads(pickle.dumps(c)).scale == c.scale


@pytest.mark.parametrize("k", [3, 4, 8])
def test_regions_of_a_model_without_its_svd_are_right(k):
    # the fast path on stances whose force model skipped the SVD: certified polygons, the inner one
    # feasible by the independent equilibrium test at its vertices, the outer one around them
    import warnings

    for i in range(4):
        c = random_wide_stance(np.random.default_rng([43, k, i]), k)
        assert ForceModel(c)._pinv is None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = poise.region(c, method="numeric", tol=1e-2)
        if r.status != "bounded":
            continue
        assert r.gap <= 1e-2
        center = r.inner.mean(axis=0)
        pts = center + (1 - 1e-6) * (r.inner - center)
        assert all(poise.equilibrium(c, p).feasible for p in pts)
        from poise._polygon import halfplanes

        a, b = halfplanes(r.outer)
        assert (r.inner @ a.T <= b + 1e-9 * c.scale).all()


@pytest.mark.skipif(__import__("poise._post_kernel", fromlist=["kernel"]).kernel() is None,
                    reason="numba missing or disabled")
def test_region_layout_is_the_numpy_steps():
    # the compiled layout of the fast path's assembly against the numpy steps it replaces, bit for
    # bit: support points a hair apart, repeated polygon vertices, tiny polygons, far stances
    from poise import _polygon, _post_kernel
    from poise._conic import Normalization

    rng = np.random.default_rng(44)
    n_drop = 0
    for n in (1, 2, 3, 4, 7, 30):
        for scale in (1e-7, 1.0, 1e4):
            for _ in range(6):
                norm = Normalization(rng.standard_normal(3) * 10.0 ** rng.uniform(-3, 3), float(10.0 ** rng.uniform(-3, 2)))
                xy = rng.standard_normal((n, 2)) * scale
                inner, outer = xy[::-1].copy(), rng.standard_normal((n + 1, 2)) * scale
                if n >= 3:
                    xy[1] = xy[0] + 1e-10 * rng.standard_normal(2)
                    inner[2] = inner[1] + 1e-13
                    outer[-1] = outer[-2]
                if rng.uniform() < 0.2:
                    xy[:] = xy[0]
                idx, pts, w_in, w_out, finite = _post_kernel.region_layout(xy, inner, outer, norm)
                step = xy - np.roll(xy, 1, axis=0)
                keep = np.sqrt(step[:, 0] ** 2 + step[:, 1] ** 2) > 1e-9
                if not keep.any():
                    keep[0] = True
                want_in = norm.xy_to_world(_polygon.drop_repeats(inner, 1e-12))
                want_out = norm.xy_to_world(_polygon.drop_repeats(outer, 0.0))
                assert idx.tolist() == np.flatnonzero(keep).tolist()
                assert pts.tobytes() == norm.xy_to_world(xy[idx]).tobytes()
                assert w_in.shape == want_in.shape and w_in.tobytes() == want_in.tobytes()
                assert w_out.shape == want_out.shape and w_out.tobytes() == want_out.tobytes()
                assert finite
                n_drop += len(inner) + len(outer) - len(w_in) - len(w_out)
    assert n_drop > 0
    bad = np.array([[0.0, 0.0], [np.nan, 1.0], [1.0, 1.0]])
    assert not _post_kernel.region_layout(bad, bad, bad, Normalization(np.zeros(3), 1.0))[4]


def test_point_contact_model_is_the_general_construction():
    # point contacts (no torsional lengths given) take the short construction; the same contacts
    # with zero torsional lengths take the general one: every matrix and list the same, bit for bit
    for raw in _stances():
        # (both from the same input: a normal normalized twice may change in its last bit)
        c = poise.Contacts(raw.points, raw.normals, raw.mu)
        general = poise.Contacts(raw.points, raw.normals, raw.mu, torsional=np.zeros(raw.k))
        a, b = ForceModel(c), ForceModel(general)
        for name in ("soft", "soft_length", "to_force", "force_rows", "torque_rows", "psi", "balance", "limit_rows",
                     "limit_rhs", "limited"):
            x, y = getattr(a, name), getattr(b, name)
            assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), name
        assert a.cone_dims == b.cone_dims and a.nvar == b.nvar and a.plain and b.plain
