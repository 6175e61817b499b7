"""One generalized-alpha step of the reduced-order velum under the paper model's flow, in
compiled code: :meth:`reduced_model.dynamics.timeint.GeneralizedAlpha.step` on a dense level
(the Craig–Bampton system), its load fixed point with Aitken's relaxation, the Woodbury contact
of :meth:`~reduced_model.dynamics.timeint.GeneralizedAlpha._contact` and the face load of
:meth:`reduced_model.dynamics.coupling.CoupledModel.run` (the face's stations, the seed paper's
eqs. 3-4 on them as :func:`reduced_model.flow.flow_on_stations` computes them, the pressure on
the face's quadrature points cut at separation by
:class:`reduced_model.dynamics.fluid_load.SeparationCut`, the load map), operation for
operation in the same order but for the products of the symmetric reduced matrices, read
from their lower triangles (:func:`add_symmetric_product`: half the bytes, the additions
reassociated); interpreted NumPy spent ~1 ms a step on these small arrays in call overhead
alone.

Numba (``cache=True``: compiled once per machine, then loaded from the cache), imported only
when a reduced solve starts (:mod:`reduced_model.dynamics.compiled_step`). The flow of the
paper model lives in this file, not beside :mod:`reduced_model.flow.paper`: Numba's cache
does not notice a change in a compiled function of another file, and a stale kernel would
run silently. tests/test_compiled_step.py holds the kernel to the interpreted path: the same
series to round-off on the baseline and the stress set, and the same flow as
``flow_on_stations`` on random channels.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: The kernel's answer ``status``: the step converged, did not (with ``force`` False), or
#: was accepted unconverged (``force`` True; the caller warns).
CONVERGED, UNCONVERGED, FORCED = 0, 1, 2
#: The load iteration's first load: none (Newmark's u_hat is the first iterate), the last
#: step's load, or the load extrapolated from the last two steps'
#: (GeneralizedAlpha._predicted_load).
NEWMARK, LAST_LOAD, EXTRAPOLATED = 0, 1, 2


@njit(cache=True)
def csr_matvec(indptr, indices, data, x):
    """y = A x for A in CSR form (scipy's csr_matvec, row by row in the same order)."""
    n = indptr.shape[0] - 1
    y = np.zeros(n)
    for i in range(n):
        total = 0.0
        for jj in range(indptr[i], indptr[i + 1]):
            total += data[jj] * x[indices[jj]]
        y[i] = total
    return y


@njit(cache=True)
def first_crossing(x, value, start, level):
    """:func:`reduced_model.flow.channel.first_crossing` (rising); NaN where it never does."""
    for j in range(start, value.shape[0]):
        if value[j] >= level:
            if j == start:
                return x[j]
            a0, a1 = value[j - 1], value[j]
            s = (level - a0) / (a1 - a0) if a1 != a0 else 0.0
            return x[j - 1] + s * (x[j] - x[j - 1])
    return np.nan


@njit(cache=True)
def paper_flow(x, gap, dp_pa, depth_m, density, separation_ratio, upstream_area_term,
               closed_gap_m):
    """:func:`reduced_model.flow.flow_on_stations` of the ``paper`` model without pressure
    recovery, p1 = max(dp, 0): (signed flow, x_sep (NaN: none), closed, A0, x of A0,
    A(x_sep)/A0 (NaN: none), p at the stations, the attached flow's p there)."""
    n = x.shape[0]
    forward = dp_pa >= 0
    xs = np.empty(n)
    area = np.empty(n)
    for k in range(n):
        j = k if forward else n - 1 - k
        xs[k] = x[j] if forward else -x[j]
        area[k] = depth_m * gap[j]
    p_inlet = max(dp_pa, 0.0)
    p1 = p_inlet if forward else p_inlet - dp_pa
    drop_total = abs(dp_pa)
    p2 = p1 - drop_total
    i_min = np.argmin(area)
    a_min = area[i_min]
    closed = a_min <= depth_m * closed_gap_m
    ratio = np.nan
    x_sep = np.nan
    flow = 0.0
    pressure = np.empty(n)
    attached = np.empty(n)
    if closed or dp_pa == 0:
        for k in range(n):
            pressure[k] = p1
            attached[k] = p1
        if closed:
            x_sep = xs[i_min]
            for k in range(i_min + 1, n):
                pressure[k] = p2
    else:
        a_sep = separation_ratio * area[i_min]
        flow = a_sep * np.sqrt(2 * drop_total / density)
        inlet_term = 1 / area[0] ** 2 if upstream_area_term else 0.0
        x_sep = first_crossing(xs, area, i_min, a_sep)
        for k in range(n):
            attached[k] = p1 - 0.5 * density * flow ** 2 * (1 / area[k] ** 2 - inlet_term)
            pressure[k] = attached[k]
        if not np.isnan(x_sep):
            jet_pressure = p1 - drop_total
            for k in range(n):
                if xs[k] > x_sep:
                    pressure[k] = jet_pressure
            ratio = np.interp(x_sep, xs, area) / a_min
    x_min = xs[i_min]
    if not forward:
        x_min = -x_min
        if not np.isnan(x_sep):
            x_sep = -x_sep
        pressure = pressure[::-1].copy()
        attached = attached[::-1].copy()
    return (flow if forward else -flow), x_sep, closed, a_min, x_min, ratio, pressure, attached


@njit(cache=True)
def face_stations(sub, face_points, free_rows, free_points, vertex_dofs, wall_x, wall_y,
                  flat_height):
    """The face's stations x (non-decreasing) and gaps (FaceFlowLoad.stations) of the load
    subset's state ``sub``; ``flat_height`` NaN: the wall is the polyline (wall_x, wall_y)."""
    position = face_points.copy()
    for r in range(free_rows.shape[0]):
        position[free_rows[r], 0] = free_points[r, 0] + sub[vertex_dofs[r, 0]]
        position[free_rows[r], 1] = free_points[r, 1] + sub[vertex_dofs[r, 1]]
    n = position.shape[0]
    x = np.empty(n)
    running = -np.inf
    for k in range(n):
        running = max(running, position[k, 0])
        x[k] = running
    gap = np.empty(n)
    for k in range(n):
        height = flat_height if not np.isnan(flat_height) else np.interp(x[k], wall_x, wall_y)
        gap[k] = max(position[k, 1] - height, 0.0)
    return x, gap


@njit(cache=True)
def upstream_factor(xq, x_sep, forward, n_facets, ends, moments_to_weights, weights):
    """SeparationCut.upstream_factor: 1 upstream of x_sep, 0 past it, the facet it cuts
    moment-fitted."""
    n_qp = weights.shape[0]
    out = np.empty(n_facets * n_qp)
    for f in range(n_facets):
        start = 0.0
        end = 0.0
        for q in range(n_qp):
            start += xq[f * n_qp + q] * ends[q, 0]
            end += xq[f * n_qp + q] * ends[q, 1]
        lo, hi = min(start, end), max(start, end)
        value = 1.0 if ((hi <= x_sep) if forward else (lo >= x_sep)) else 0.0
        for q in range(n_qp):
            out[f * n_qp + q] = value
        if lo < x_sep < hi:
            xi_cut = (x_sep - start) / (end - start)
            if (end > start) == forward:
                a, b = 0.0, xi_cut
            else:
                a, b = xi_cut, 1.0
            moments = np.empty(n_qp)
            for k in range(1, n_qp + 1):
                moments[k - 1] = (b ** k - a ** k) / k
            for q in range(n_qp):
                fitted = 0.0
                for k in range(n_qp):
                    fitted += moments_to_weights[q, k] * moments[k]
                out[f * n_qp + q] = fitted / weights[q]
    return out


@njit(cache=True)
def face_load(sub, dp_pa, p_other, face, flow_settings):
    """The face's load on the load subset (CoupledModel.run's ``face_load``) and its flow:
    (load, stations x, gaps, flow answer of :func:`paper_flow`)."""
    (face_points, free_rows, free_points, vertex_dofs, wall_x, wall_y, _slopes, flat_height,
     points_x, x_indptr, x_indices, x_data, l_indptr, l_indices, l_data, n_facets, ends,
     moments_to_weights, weights, load_past_separation) = face
    depth_m, density, separation_ratio, upstream_area_term, closed_gap_m = flow_settings
    x, gap = face_stations(sub, face_points, free_rows, free_points, vertex_dofs, wall_x, wall_y,
                           flat_height)
    flow = paper_flow(x, gap, dp_pa, depth_m, density, separation_ratio, upstream_area_term,
                      closed_gap_m)
    x_sep, attached_stations = flow[1], flow[7]
    xq = points_x + csr_matvec(x_indptr, x_indices, x_data, sub)
    attached = np.interp(xq, x, attached_stations)
    pressure = np.empty(xq.shape[0])
    if np.isnan(x_sep):
        for k in range(xq.shape[0]):
            pressure[k] = attached[k] - p_other
    else:
        forward = dp_pa >= 0
        p_inlet = max(dp_pa, 0.0)
        jet = p_inlet - dp_pa if forward else p_inlet
        upstream = upstream_factor(xq, x_sep, forward, n_facets, ends, moments_to_weights,
                                   weights)
        for k in range(xq.shape[0]):
            pressure[k] = upstream[k] * (attached[k] - p_other)
            if load_past_separation:
                pressure[k] += (1 - upstream[k]) * (jet - p_other)
    return csr_matvec(l_indptr, l_indices, l_data, pressure), x, gap, flow


@njit(cache=True)
def gaps(sub, face):
    """Gap and wall slope at each free face vertex (Wall.gap_and_slope)."""
    free_points, vertex_dofs, wall_x, wall_y, slopes, flat_height = \
        face[2], face[3], face[4], face[5], face[6], face[7]
    m = free_points.shape[0]
    gap = np.empty(m)
    slope = np.zeros(m)
    for r in range(m):
        px = free_points[r, 0] + sub[vertex_dofs[r, 0]]
        py = free_points[r, 1] + sub[vertex_dofs[r, 1]]
        if not np.isnan(flat_height):
            gap[r] = py - flat_height
        else:
            gap[r] = py - np.interp(px, wall_x, wall_y)
            segment = np.searchsorted(wall_x, px, side="right") - 1
            slope[r] = slopes[min(max(segment, 0), slopes.shape[0] - 1)]
    return gap, slope


@njit(cache=True)
def contact(inverse, n_sub, x, guess, active, frozen, face):
    """GeneralizedAlpha._contact on a dense level (W = A^-1 E_R, the symmetric inverse's
    first n_sub columns, read as its rows): (x, active, lam, WG, unsettled), ``unsettled``
    True when the active set did not settle."""
    vertex_dofs = face[3]
    n = inverse.shape[0]
    m = active.shape[0]
    base = x
    have_guess = False
    gap = np.empty(0)
    slope = np.empty(0)
    lam = np.zeros(0)
    WG = np.zeros((n, 0))
    for _ in range(2 * m + 1):
        x = base
        lam = np.zeros(0)
        WG = np.zeros((n, 0))
        idx = np.flatnonzero(active)
        k = idx.shape[0]
        if k:
            if not have_guess:
                gap, slope = gaps(guess, face)
                have_guess = True
            dx = vertex_dofs[idx, 0]
            dy = vertex_dofs[idx, 1]
            s = slope[idx]
            WG = np.empty((n, k))
            any_slope = np.any(s != 0)
            for j in range(k):
                row_y, row_x = inverse[dy[j]], inverse[dx[j]]
                for i in range(n):
                    WG[i, j] = row_y[i] - row_x[i] * s[j] if any_slope else row_y[i]
            Z = WG[:n_sub]
            compliance = np.empty((k, k))
            for i in range(k):
                for j in range(k):
                    compliance[i, j] = Z[dy[i], j] - s[i] * Z[dx[i], j]
            flexibility = np.linalg.inv(compliance)
            rhs = np.empty(k)
            for i in range(k):
                target = guess[dy[i]] - s[i] * guess[dx[i]] - gap[idx[i]]
                rhs[i] = target - (x[dy[i]] - s[i] * x[dx[i]])
            lam = flexibility @ rhs
            x = base + Z @ lam
        if frozen:
            return x, active, lam, WG, False
        gap_new, _ = gaps(x, face)
        bound = -1e-12 * (1 + np.abs(gap_new).max())
        entering = gap_new < bound
        if not k and not entering.any():
            return x, active, lam, WG, False
        new_active = active | entering
        for j in range(k):
            if lam[j] < 0:
                new_active[idx[j]] = False
        if np.array_equal(new_active, active):
            return x, active, lam, WG, False
        active = new_active
    return x, active, lam, WG, True


@njit(cache=True, fastmath={"reassoc", "contract"})
def add_symmetric_product(A, n, x, y):
    """y += A[:n, :n] x for a symmetric A, from its lower triangle alone: half the bytes of
    a general product, which reads the matrix from the last-level cache (the velum's 275 x
    275 matrices are 605 kB each, a core's L2 512 kB) and is bound by that. Four rows at a
    time, as BLAS's dsymv does: each row's dot with x and its column's update of y share
    one read of the row. The additions are reassociated (SIMD partial sums), so the answer
    differs from A @ x by round-off (a few ulps of |A| |x|); A's strict upper triangle is
    not read."""
    i = 0
    while i + 4 <= n:
        x0, x1, x2, x3 = x[i], x[i + 1], x[i + 2], x[i + 3]
        r0, r1, r2, r3 = A[i], A[i + 1], A[i + 2], A[i + 3]
        s0 = s1 = s2 = s3 = 0.0
        for j in range(i):
            xj = x[j]
            a0, a1, a2, a3 = r0[j], r1[j], r2[j], r3[j]
            s0 += a0 * xj
            s1 += a1 * xj
            s2 += a2 * xj
            s3 += a3 * xj
            y[j] += a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3
        # the 4 x 4 diagonal block: its lower triangle, and its mirror
        s0 += r0[i] * x0
        s1 += r1[i] * x0 + r1[i + 1] * x1
        s2 += r2[i] * x0 + r2[i + 1] * x1 + r2[i + 2] * x2
        s3 += r3[i] * x0 + r3[i + 1] * x1 + r3[i + 2] * x2 + r3[i + 3] * x3
        y[i] += s0 + r1[i] * x1 + r2[i] * x2 + r3[i] * x3
        y[i + 1] += s1 + r2[i + 1] * x2 + r3[i + 1] * x3
        y[i + 2] += s2 + r3[i + 2] * x3
        y[i + 3] += s3
        i += 4
    for k in range(i, n):
        row = A[k]
        xk = x[k]
        total = 0.0
        for j in range(k):
            total += row[j] * x[j]
            y[j] += row[j] * xk
        y[k] += total + row[k] * xk


@njit(cache=True, fastmath={"reassoc", "contract"})
def rows_product(A, first, last, x):
    """A[first:last, :len(x)] x, the rows' dots reassociated (SIMD partial sums)."""
    m = x.shape[0]
    y = np.empty(last - first)
    for i in range(first, last):
        row = A[i]
        total = 0.0
        for j in range(m):
            total += row[j] * x[j]
        y[i - first] = total
    return y


@njit(cache=True)
def symmetric_product(A, n, x):
    """A[:n, :n] x for a symmetric A (:func:`add_symmetric_product`)."""
    y = np.zeros(n)
    add_symmetric_product(A, n, x, y)
    return y


@njit(cache=True)
def is_symmetric(A):
    """Whether the square A is its own transpose, bit for bit."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i):
            if A[i, j] != A[j, i]:
                return False
    return True


@njit(cache=True)
def symmetric_from_lower(lower):
    """The symmetric matrix whose lower triangle (with the diagonal) is ``lower``'s, as a new
    C-ordered array; ``lower``'s strict upper triangle is not read (LAPACK's dpotri leaves
    it as it was)."""
    n = lower.shape[0]
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            out[i, j] = lower[i, j]
        for j in range(i + 1, n):
            out[i, j] = lower[j, i]
    return out


@njit(cache=True)
def _max_abs(v):
    out = 0.0
    for value in v:
        out = max(out, abs(value))
    return out


@njit(cache=True)
def step(M, D, K, inverse, mask, u, v, a, f_n, predictor, f_previous, ratio, dt, alpha, rtol,
         atol, max_fixed_point, fixed_point_tol, force, active, dp_pa, p_other, face,
         flow_settings):
    """GeneralizedAlpha.step on a dense level with the coupled face load and contact.
    M, D, K and the level's ``inverse`` A^-1 are symmetric (a Craig–Bampton model's, A^-1
    mirrored from its Cholesky inverse) and only their lower triangles are read
    (:func:`add_symmetric_product`); W = A^-1[:, R] and S = A^-1[R, R] are read from
    ``inverse``. ``alpha`` = (alpha_m, alpha_f, beta, gamma); ``predictor`` the load
    iteration's first load (:data:`NEWMARK`, :data:`LAST_LOAD` or :data:`EXTRAPOLATED`:
    f_n + (f_n - f_previous) ratio). Returns (status, u, v, a, load, active, lam, error,
    iterations, unsettled contact calls, last change, stations x, gaps, flow)."""
    am, af, b, g = alpha
    n_sub = f_n.shape[0]
    n = u.shape[0]
    u_hat = u + dt * v + dt ** 2 * (0.5 - b) * a
    v_hat = v + dt * (1 - g) * a
    history = np.zeros(n)
    add_symmetric_product(M, n, (1 - am) / (b * dt ** 2) * u_hat - am * a, history)
    add_symmetric_product(D, n, (1 - af) * (g / (b * dt) * u_hat - v_hat) - af * v, history)
    add_symmetric_product(K, n, -af * u, history)
    history[:n_sub] += af * f_n
    y0 = symmetric_product(inverse, n, history)
    y0_sub = y0[:n_sub].copy()
    unsettled = 0
    if predictor != NEWMARK:
        f_predicted = f_n if predictor == LAST_LOAD else f_n + (f_n - f_previous) * ratio
        guess = y0_sub + (1 - af) * symmetric_product(inverse, n_sub, f_predicted)
        guess, active, _, _, _ = contact(inverse, n_sub, guess, guess, active, False, face)
    else:
        guess = u_hat[:n_sub].copy()
    omega = 1.0
    residual = np.zeros(n_sub)
    have_residual = False
    seen = np.zeros((max_fixed_point + 1, active.shape[0]), dtype=np.bool_)
    seen[0] = active
    n_seen = 1
    frozen = False
    change = np.inf
    iterations = 0
    converged = False
    f_new = f_n
    new = y0_sub.copy()
    lam = np.zeros(0)
    WG = np.zeros((n, 0))
    for _ in range(max_fixed_point):
        iterations += 1
        f_new = face_load(guess, dp_pa, p_other, face, flow_settings)[0]
        trial = y0_sub + (1 - af) * symmetric_product(inverse, n_sub, f_new)
        new, active_new, lam, WG, bad = contact(inverse, n_sub, trial, guess, active, frozen,
                                                face)
        unsettled += bad
        settled = np.array_equal(active_new, active)
        if not settled:
            cycle = False
            for k in range(n_seen):
                if np.array_equal(active_new, seen[k]):
                    cycle = True
            if cycle:
                active_new = active | active_new
                new, active_new, lam, WG, bad = contact(inverse, n_sub, trial, guess, active_new,
                                                        True, face)
                unsettled += bad
                frozen = True
        seen[n_seen] = active_new
        n_seen += 1
        settled = np.array_equal(active_new, active)
        change = _max_abs(new - guess) / (atol + rtol * _max_abs(new))
        if change < fixed_point_tol and settled:
            guess, active = new, active_new
            converged = True
            break
        r_new = new - guess
        if have_residual and settled:
            dr = r_new - residual
            denom = dr @ dr
            if denom > 0:
                omega = min(max(-omega * (residual @ dr) / denom, 0.05), 1.5)
        else:
            omega = 1.0
        residual = r_new
        have_residual = True
        guess, active = guess + omega * r_new, active_new
    status = CONVERGED
    if not converged:
        if change >= 1.0 and not force:
            status = UNCONVERGED
        elif change >= 1.0:
            status = FORCED
    # u = y0 + W (1 - af) f + WG lam: on the load subset that is the last iterate's ``new``
    # itself (S = W[R], Z = WG[R]), so only the modal rows take a product
    u_new = np.empty(y0.shape[0])
    u_new[:n_sub] = new
    u_new[n_sub:] = y0[n_sub:] + rows_product(inverse, n_sub, n, (1 - af) * f_new)
    if WG.shape[1]:
        u_new[n_sub:] += WG[n_sub:] @ lam
    a_new = (u_new - u_hat) / (b * dt ** 2)
    v_new = v_hat + g * dt * a_new
    error = (b - 1 / 6) * dt ** 2 * (a_new - a)
    scale = atol + rtol * _max_abs(u_new[mask])
    err = _max_abs(error[mask]) / scale
    load, x, gap, flow = face_load(u_new[:n_sub].copy(), dp_pa, p_other, face, flow_settings)
    return (status, u_new, v_new, a_new, load, active, lam, err, iterations, unsettled, change,
            x, gap, flow)


@njit(cache=True)
def stations_flow(x, gap, dp_pa, flow_settings):
    """The flow rate of the paper model on stations (the rigid channel's, every record)."""
    depth_m, density, separation_ratio, upstream_area_term, closed_gap_m = flow_settings
    return paper_flow(x, gap, dp_pa, depth_m, density, separation_ratio, upstream_area_term,
                      closed_gap_m)[0]


@njit(cache=True)
def stations_flows(x, gap, dp_pa, flow_settings):
    """:func:`stations_flow` at each drop of ``dp_pa``."""
    flows = np.empty(dp_pa.shape[0])
    for k in range(dp_pa.shape[0]):
        flows[k] = stations_flow(x, gap, dp_pa[k], flow_settings)
    return flows
