/*
 * kernels.inc -- the device kernels of the device engine (gpu.h): one
 * thread per particle or per slot, in the backend layer's GPU_DEVFN and
 * GPU_KERNEL (engine.inc's head lists it).  Included by engine.inc, between
 * the device data (gdev, gstat, glist, gpu_sim) and the host orchestration
 * that launches these kernels; nothing else includes it.
 *
 *   device helpers      approach rate, cell keys and lookups, neighbour scan
 *   particle passes     k_kick_drift, k_gather
 *   reductions          booked energies by block, the largest displacement
 *   the contact pass    gpu_contact_slot, one kernel and launcher per
 *                       combination of effects (gpu_passes)
 *   the neighbour build cell keys and table, counts, fill, reverse index
 */

/* ------------------------------------------------------------ device helpers */

GPU_DEVFN double gpu_approach_rate(const double *v, int64_t i, int64_t j, const double nc[3])
{
    return -((v[3 * i] - v[3 * j]) * nc[0] + (v[3 * i + 1] - v[3 * j + 1]) * nc[1] +
             (v[3 * i + 2] - v[3 * j + 2]) * nc[2]);
}

GPU_DEVFN int64_t gpu_pack_key(int64_t cx, int64_t cy, int64_t cz)
{
    return ((cx + GPU_KEY_OFF) << (2 * GPU_KEY_BITS)) | ((cy + GPU_KEY_OFF) << GPU_KEY_BITS) | (cz + GPU_KEY_OFF);
}

/* Index of key in the sorted unique keys, or -1. */
GPU_DEVFN int64_t gpu_find_cell(const uint64_t *ukey, int64_t ncells, uint64_t key)
{
    int64_t lo = 0, hi = ncells;
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (ukey[mid] < key)
            lo = mid + 1;
        else
            hi = mid;
    }
    return (lo < ncells && ukey[lo] == key) ? lo : -1;
}

/* Slot of j in the list of i (slots sorted by j), or -1. */
GPU_DEVFN int64_t gpu_find_slot(const int32_t *start, const int32_t *sj, int64_t i, int32_t j)
{
    int64_t lo = start[i], hi = start[i + 1], end = hi;
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (sj[mid] < j)
            lo = mid + 1;
        else
            hi = mid;
    }
    return (lo < end && sj[lo] == j) ? lo : -1;
}

/* The j > i within the pair cutoff of i; with out, writes them sorted by j
 * (the CPU list's order, nlist.c). */
GPU_DEVFN int32_t gpu_neighbours(const gdev *d, int64_t i, int32_t *out)
{
    const double *x = d->x;
    int64_t c[3];
    for (int a = 0; a < 3; a++)
        c[a] = (int64_t)floor(x[3 * i + a] * d->inv_edge);
    const pair_kernel *row = &d->pk[d->mat[i] * d->nm];
    int32_t cnt = 0;
    for (int dx = -1; dx <= 1; dx++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dz = -1; dz <= 1; dz++) {
                int64_t cell = gpu_find_cell(d->ukey, d->ncells, (uint64_t)gpu_pack_key(c[0] + dx, c[1] + dy, c[2] + dz));
                if (cell < 0)
                    continue;
                for (int32_t q = d->ufirst[cell]; q < d->ufirst[cell + 1]; q++) {
                    int64_t j = d->order[q];
                    if (j <= i)
                        continue;
                    double e0 = x[3 * i] - x[3 * j], e1 = x[3 * i + 1] - x[3 * j + 1], e2 = x[3 * i + 2] - x[3 * j + 2];
                    if (!(e0 * e0 + e1 * e1 + e2 * e2 < row[d->mat[j]].cut2))
                        continue;
                    int32_t p = cnt++;
                    if (!out)
                        continue;
                    while (p > 0 && out[p - 1] > (int32_t)j) {
                        out[p] = out[p - 1];
                        p--;
                    }
                    out[p] = (int32_t)j;
                }
            }
    return cnt;
}

/* ------------------------------------------------------------ particle passes */

/* Half kick, drift, squared displacement since the build (the opening pass
 * of engine/contact_pass.c particle_chunk, PASS_OPEN). */
GPU_KERNEL(k_kick_drift)
{
    int64_t p = tid;
    int mt = d->mat[p];
    double a = d->hdt * d->inv_mass[mt];
    double *x = &d->x[3 * p], *v = &d->v[3 * p];
    const double *F = &d->f[3 * p];
    double d2 = 0.0;
    for (int c = 0; c < 3; c++) {
        v[c] += a * F[c];
        x[c] += d->dt * v[c];
        double u = x[c] - d->x_ref[3 * p + c];
        d2 += u * u;
    }
    if (d->torque) {
        double b = d->hdt * d->inv_inertia[mt];
        double *w = &d->w[3 * p];
        const double *M = &d->t[3 * p];
        for (int c = 0; c < 3; c++)
            w[c] += b * M[c];
    }
    d->d2[p] = isfinite(d2) ? d2 : INFINITY;
}

/* Gathers the slot forces of particle p in slot order (the slots where it
 * is j, then its own), then the closing
 * half kick (the CPU engine's gather and PASS_CLOSE, engine/contact_pass.c). */
GPU_KERNEL(k_gather)
{
    int64_t p = tid;
    const int64_t ss = d->ss;
    const double *sf = d->sf, *sti = d->sti, *stj = d->stj;
    double F[3] = {0, 0, 0}, M[3] = {0, 0, 0};
    for (int32_t r = d->rev_start[p]; r < d->rev_start[p + 1]; r++) {
        int64_t k = d->rev_slot[r];
        F[0] -= sf[k];
        F[1] -= sf[ss + k];
        F[2] -= sf[2 * ss + k];
    }
    for (int32_t k = d->start[p]; k < d->start[p + 1]; k++) {
        F[0] += sf[k];
        F[1] += sf[ss + k];
        F[2] += sf[2 * ss + k];
    }
    for (int c = 0; c < 3; c++)
        d->f[3 * p + c] = F[c];
    if (d->torque) {
        for (int32_t r = d->rev_start[p]; r < d->rev_start[p + 1]; r++) {
            int64_t k = d->rev_slot[r];
            M[0] += stj[k];
            M[1] += stj[ss + k];
            M[2] += stj[2 * ss + k];
        }
        for (int32_t k = d->start[p]; k < d->start[p + 1]; k++) {
            M[0] += sti[k];
            M[1] += sti[ss + k];
            M[2] += sti[2 * ss + k];
        }
        for (int c = 0; c < 3; c++)
            d->t[3 * p + c] = M[c];
    }
    int mt = d->mat[p];
    int bad = 0;
    double a = d->hdt * d->inv_mass[mt];
    for (int c = 0; c < 3; c++) {
        d->v[3 * p + c] += a * F[c];
        bad |= !isfinite(d->v[3 * p + c]);
    }
    if (d->torque) {
        double b = d->hdt * d->inv_inertia[mt];
        for (int c = 0; c < 3; c++) {
            d->w[3 * p + c] += b * M[c];
            bad |= !isfinite(d->w[3 * p + c]);
        }
    }
    if (bad)
        GPU_ATOMIC_MIN(&d->st->nonfinite_step, (long long)d->step + 1);
}

/* ------------------------------------------------------------ reductions */

/* The booked energies, summed exactly as the CPU engine sums them (sim.c
 * block_sum, engine/contact_pass.c): per block of SIM_BLOCK slots in slot order,
 * then the block sums in block order, then into the totals.  A slot that
 * books nothing adds +0.0, which leaves a sum unchanged (a sum that starts
 * at +0.0 is never -0.0 in round-to-nearest), so the totals are bitwise the
 * CPU engine's.  Thread t of k_book_blocks: sum channel t / nblocks, block
 * t % nblocks; k_book_total: one thread per sum channel. */
GPU_KERNEL(k_book_blocks)
{
    int64_t c = tid / d->red_out_len, b = tid % d->red_out_len, m = d->red_len;
    int64_t k0 = b * SIM_BLOCK, k1 = k0 + SIM_BLOCK < m ? k0 + SIM_BLOCK : m;
    double s = 0.0;
    if (c == 0) {
        const double *f = d->red_in + CH_FORMED * m, *fs = d->red_in + CH_FORMED_SUB * m;
        for (int64_t k = k0; k < k1; k++) {
            s += f[k];
            s += fs[k];
        }
    } else {
        const double *in = d->red_in + (c + 1) * m;
        for (int64_t k = k0; k < k1; k++)
            s += in[k];
    }
    d->red_out[c * d->red_out_len + b] = s;
}

GPU_KERNEL(k_book_total)
{
    int64_t c = tid, nb = d->red_out_len;
    const double *in = d->red_out + c * nb;
    double s = 0.0;
    for (int64_t b = 0; b < nb; b++)
        s += in[b];
    d->sums[c] = s;
}

GPU_KERNEL(k_reduce_max)
{
    int64_t q = tid;
    int64_t a = q * GPU_CHUNK, b = a + GPU_CHUNK < d->red_len ? a + GPU_CHUNK : d->red_len;
    double s = 0.0;
    for (int64_t k = a; k < b; k++)
        s = d->red_in[k] > s ? d->red_in[k] : s;
    d->red_out[q] = s;
}

/* Folds the step's sums and counters into the totals (one thread, so the
 * order of the additions is fixed). */
GPU_KERNEL(k_accumulate)
{
    (void)tid;
    gstat *st = d->st;
    const double *s = d->sums;
    st->e_formed += s[0];
    st->e_broken += s[CH_BROKEN - 1];
    if (d->ch_damp >= 0)
        st->e_damp += s[d->ch_damp - 1];
    if (d->ch_s >= 0)
        st->e_inel_s += s[d->ch_s - 1];
    if (d->ch_r >= 0)
        st->e_inel_r += s[d->ch_r - 1];
    if (d->ch_t >= 0)
        st->e_inel_t += s[d->ch_t - 1];
    st->t_created += st->created;
    st->t_deleted += st->deleted;
    st->t_inel_s += st->n_inel_s;
    st->t_inel_r += st->n_inel_r;
    st->t_inel_t += st->n_inel_t;
    st->t_contacts = st->contacts;
    st->created = st->deleted = st->n_inel_s = st->n_inel_r = st->n_inel_t = st->contacts = 0;
}

GPU_KERNEL(k_store_max)
{
    (void)tid;
    d->st->maxd2 = d->red_out[0];
}

/* ------------------------------------------------------------ the contact pass */

GPU_DEVFN void gpu_zero_outputs(const gdev *d, int64_t k, int TORQUE)
{
    const int64_t ss = d->ss;
    for (int c = 0; c < 3; c++) {
        d->sf[c * ss + k] = 0.0;
        if (TORQUE)
            d->sti[c * ss + k] = d->stj[c * ss + k] = 0.0;
    }
}

/* Steps 3-6 of the time step for slot k: engine/contact_pass.c slot_update, the
 * reference of the CPU engine's pass, operation for operation. */
GPU_DEVFN void gpu_contact_slot(const gdev *d, int64_t k, const int NORMAL, const int DAMP, const int SLIDE,
                                const int ROLL, const int TWIST)
{
    const int PTR = SLIDE || ROLL;
    const int TORQUE = SLIDE || ROLL || TWIST;
    const int64_t m = d->m;
    const double dt_book = d->dt_book;
    const size_t ss = (size_t)d->ss;
    const double *x = d->x, *v = d->v, *w = d->w;
    double *book = d->book;
    double b_formed = 0.0, b_formed_sub = 0.0, b_broken = 0.0, b_damp = 0.0, b_inel_s = 0.0, b_inel_r = 0.0, b_inel_t = 0.0;
    const int64_t i = d->si[k], j = d->sj[k];
    const pair_kernel *pk = &d->pk[d->mat[i] * d->nm + d->mat[j]];
    double dx[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
    double d2 = v3_norm2(dx);
    int state = d->inc[k];
    int contact_now = 0;

    if (!state && !(d2 < pk->touch2)) {
        gpu_zero_outputs(d, k, TORQUE);
        goto book;
    }
    {
        double dd = sqrt(d2);
        if (!(dd > GPU_COINCIDENT_FRACTION * pk->sumr)) {
            GPU_ATOMIC_MIN(&d->st->bad_slot, (long long)k);
            GPU_ATOMIC_MIN(&d->st->bad_slot_step, (long long)d->step + 1);
            gpu_zero_outputs(d, k, TORQUE);
            goto book;
        }
        double inv_d = 1.0 / dd;
        double nc[3] = {dx[0] * inv_d, dx[1] * inv_d, dx[2] * inv_d};
        double delta = pk->sumr - dd;
        double ni[3] = {0, 0, 0}, nj[3] = {0, 0, 0}, phi = 0.0;
        double pi_[3] = {0, 0, 0}, pj_[3] = {0, 0, 0}; /* the previous step's (corrected) pointers */
        double sv[3] = {0, 0, 0}, b_num = pk->sumr;
        double sqrt_q = 1.0;
        double fd_prev = 0.0;
        double sub = 0.0;

        if (state) {
            if (PTR) {
                /* by this step's rotation of each particle, theta = omega_half dt */
                double thi[3] = {w[3 * i] * dt_book, w[3 * i + 1] * dt_book, w[3 * i + 2] * dt_book};
                double thj[3] = {w[3 * j] * dt_book, w[3 * j + 1] * dt_book, w[3 * j + 2] * dt_book};
                slot_load3(d->ni, ss, (size_t)k, pi_);
                slot_load3(d->nj, ss, (size_t)k, pj_);
                v3_rotate(thi, pi_, ni);
                v3_rotate(thj, pj_, nj);
                v3_renormalise_near_unit(ni);
                v3_renormalise_near_unit(nj);
            }
            if (TWIST) {
                double ncp[3];
                slot_load3(d->ncp, ss, (size_t)k, ncp);
                phi = d->phi[k] + twisting_wada_increment(dt_book, &w[3 * i], &w[3 * j], ncp, nc);
            }
            if (NORMAL)
                sqrt_q = d->sq[k];
            if (DAMP)
                fd_prev = d->fdp[k];
            if (dd > pk->break_d) {
                if (DAMP)
                    b_damp += 0.5 * fd_prev * gpu_approach_rate(v, i, j, nc) * dt_book;
                double e = NORMAL ? pk->un_break : 0.0;
                if (SLIDE) {
                    double s_at_break[3], bb;
                    sliding_wada_displacement(ni, nj, nc, pk->ri, pk->rj, dd, s_at_break, &bb);
                    e += sliding_wada_energy(pk->ks, s_at_break);
                }
                if (ROLL)
                    e += rolling_wada_energy(pk->kr, pk->R, ni, nj);
                if (TWIST)
                    e += twisting_wada_energy(pk->kt, phi);
                b_broken += e;
                GPU_ATOMIC_ADD(&d->st->deleted, 1LL);
                d->inc[k] = 0;
                gpu_zero_outputs(d, k, TORQUE);
                goto book;
            }
            if (TWIST) {
                double phi_u = phi;
                double drop = twisting_wada_clip(pk->kt, pk->phit_crit, &phi);
                if (drop > 0.0) {
                    b_inel_t += drop - 0.5 * pk->kt * (phi_u - phi) * (phi_u - d->phi[k]);
                    GPU_ATOMIC_ADD(&d->st->n_inel_t, 1LL);
                }
            }
            if (PTR) {
                double nio[3] = {ni[0], ni[1], ni[2]}, njo[3] = {nj[0], nj[1], nj[2]}, s_pre[3];
                /* both limits even when one spring is off: the guard of a partial
                 * effect set (inelastic_wada.h) */
                int mask = inelastic_wada_update(ni, nj, nc, pk->ri, pk->rj, pk->s_crit, pk->xi_crit, s_pre, sv,
                                                 &b_num);
                if (mask) {
                    if (SLIDE) {
                        double no[3];
                        for (int c = 0; c < 3; c++)
                            no[c] = dx[c] - dt_book * (v[3 * i + c] - v[3 * j + c]);
                        v3_normalise(no);
                        double ci = v3_dot(pi_, no), cj = v3_dot(pj_, no), ov = 0.0;
                        for (int c = 0; c < 3; c++) {
                            double sn = pk->ri * (pi_[c] - ci * no[c]) - pk->rj * (pj_[c] - cj * no[c]);
                            ov += (s_pre[c] - sv[c]) * (s_pre[c] - sn);
                        }
                        b_inel_s += sliding_wada_energy(pk->ks, s_pre) - sliding_wada_energy(pk->ks, sv) -
                                    0.5 * pk->ks * ov;
                    }
                    if (ROLL) {
                        double ov = 0.0;
                        for (int c = 0; c < 3; c++) {
                            double xu = nio[c] + njo[c], xc = ni[c] + nj[c], xn = pi_[c] + pj_[c];
                            ov += (xu - xc) * (xu - xn);
                        }
                        b_inel_r += rolling_wada_energy(pk->kr, pk->R, nio, njo) -
                                    rolling_wada_energy(pk->kr, pk->R, ni, nj) - 0.5 * pk->kr * pk->R * pk->R * ov;
                    }
                    /* a free mode held at its limit is not an inelastic event */
                    if (SLIDE && (mask & INELASTIC_SLIDING))
                        GPU_ATOMIC_ADD(&d->st->n_inel_s, 1LL);
                    if (ROLL && (mask & INELASTIC_ROLLING))
                        GPU_ATOMIC_ADD(&d->st->n_inel_r, 1LL);
                }
            }
        } else {
            d->inc[k] = 1;
            GPU_ATOMIC_ADD(&d->st->created, 1LL);
            if (PTR) {
                ni[0] = -nc[0], ni[1] = -nc[1], ni[2] = -nc[2];
                nj[0] = nc[0], nj[1] = nc[1], nj[2] = nc[2];
            }
            if (NORMAL) {
                sqrt_q = jkr_solve_s(delta * pk->inv_delta0, 1.0);
                b_formed -= pk->fcdc * jkr_energy_over_fcdc(sqrt_q);
            }
            if (d->creation == DUST_CREATION_SUBSTEP && dt_book > 0.0) {
                double u = gpu_approach_rate(v, i, j, nc);
                double frac = (u > 0.0) ? delta / (u * dt_book) : 0.5;
                sub = (frac < 1.0 ? frac : 1.0) - 0.5;
            }
        }

        double fn = 0.0, a = 0.0;
        if (NORMAL) {
            sqrt_q = jkr_solve_s(delta * pk->inv_delta0, sqrt_q);
            d->sq[k] = sqrt_q;
            fn = pk->fc * jkr_force_over_fc(sqrt_q);
            a = pk->a0 * sqrt_q * sqrt_q;
            if (sub != 0.0) {
                double fx = sub * fn;
                fn += fx;
                b_formed_sub += fx * gpu_approach_rate(v, i, j, nc) * dt_book;
            }
        }
        if (DAMP) {
            double rate = gpu_approach_rate(v, i, j, nc);
            double fd = (DAMP == DAMPING_VISCOUS) ? damping_viscous_force(pk->c_damp, rate)
                                                  : damping_viscoelastic_force(pk->c_damp, a, rate);
            fn += fd;
            b_damp += 0.5 * (fd_prev + fd) * rate * dt_book;
            d->fdp[k] = fd;
        }
        double fi[3] = {fn * nc[0], fn * nc[1], fn * nc[2]};
        double mi[3] = {0, 0, 0}, mj[3] = {0, 0, 0};
        if (SLIDE)
            sliding_wada_force(pk->ks, sv, b_num * inv_d, ni, nj, pk->ri, pk->rj, fi, mi, mj);
        if (ROLL)
            rolling_wada_torque(pk->kr, pk->R, ni, nj, mi, mj);
        if (TWIST) {
            twisting_wada_torque(pk->kt, phi, nc, mi, mj);
            d->phi[k] = phi;
            slot_store3(d->ncp, ss, (size_t)k, nc);
        }
        if (PTR) {
            slot_store3(d->ni, ss, (size_t)k, ni);
            slot_store3(d->nj, ss, (size_t)k, nj);
        }
        slot_store3(d->sf, ss, (size_t)k, fi);
        if (TORQUE) {
            slot_store3(d->sti, ss, (size_t)k, mi);
            slot_store3(d->stj, ss, (size_t)k, mj);
        }
        contact_now = 1;
    }
book:
    book[CH_FORMED * m + k] = b_formed;
    book[CH_FORMED_SUB * m + k] = b_formed_sub;
    book[CH_BROKEN * m + k] = b_broken;
    if (DAMP)
        book[d->ch_damp * m + k] = b_damp;
    if (SLIDE)
        book[d->ch_s * m + k] = b_inel_s;
    if (ROLL)
        book[d->ch_r * m + k] = b_inel_r;
    if (TWIST)
        book[d->ch_t * m + k] = b_inel_t;
    if (contact_now)
        GPU_ATOMIC_ADD(&d->st->contacts, 1LL);
}

/* One kernel per combination of effects (as engine/contact_pass.c). */
#define GPU_PASS(N, D, S, R, T)                                                                                  \
    GPU_KERNEL(k_pass_##N##D##S##R##T) { gpu_contact_slot(d, tid, N, D, S, R, T); }
#define GPU_PASS_T(N, D, S, R) GPU_PASS(N, D, S, R, 0) GPU_PASS(N, D, S, R, 1)
#define GPU_PASS_R(N, D, S) GPU_PASS_T(N, D, S, 0) GPU_PASS_T(N, D, S, 1)
#define GPU_PASS_S(N, D) GPU_PASS_R(N, D, 0) GPU_PASS_R(N, D, 1)
#define GPU_PASS_D(N) GPU_PASS_S(N, 0) GPU_PASS_S(N, 1) GPU_PASS_S(N, 2)
GPU_PASS_D(0)
GPU_PASS_D(1)

typedef void (*gpu_pass_launcher)(gpu_sim *g);
#define GPU_LAUNCHER(N, D, S, R, T)                                                                              \
    static void launch_pass_##N##D##S##R##T(gpu_sim *g) { GPU_LAUNCH(g, k_pass_##N##D##S##R##T, g->d.m); }
#define GPU_LAUNCHER_T(N, D, S, R) GPU_LAUNCHER(N, D, S, R, 0) GPU_LAUNCHER(N, D, S, R, 1)
#define GPU_LAUNCHER_R(N, D, S) GPU_LAUNCHER_T(N, D, S, 0) GPU_LAUNCHER_T(N, D, S, 1)
#define GPU_LAUNCHER_S(N, D) GPU_LAUNCHER_R(N, D, 0) GPU_LAUNCHER_R(N, D, 1)
#define GPU_LAUNCHER_D(N) GPU_LAUNCHER_S(N, 0) GPU_LAUNCHER_S(N, 1) GPU_LAUNCHER_S(N, 2)
GPU_LAUNCHER_D(0)
GPU_LAUNCHER_D(1)

#define GPU_ROW(N, D, S, R) launch_pass_##N##D##S##R##0, launch_pass_##N##D##S##R##1
#define GPU_ROWS_R(N, D, S) GPU_ROW(N, D, S, 0), GPU_ROW(N, D, S, 1)
#define GPU_ROWS_S(N, D) GPU_ROWS_R(N, D, 0), GPU_ROWS_R(N, D, 1)
#define GPU_ROWS_D(N) GPU_ROWS_S(N, 0), GPU_ROWS_S(N, 1), GPU_ROWS_S(N, 2)
/* Flat: index ((((N * DAMPING_COUNT + D) * 2 + S) * 2 + R) * 2 + T). */
static const gpu_pass_launcher gpu_passes[NORMAL_COUNT * DAMPING_COUNT * 8] = {GPU_ROWS_D(0), GPU_ROWS_D(1)};

/* ------------------------------------------------------------ the neighbour build */

GPU_KERNEL(k_cell_keys)
{
    int64_t p = tid;
    int64_t c[3];
    for (int a = 0; a < 3; a++) {
        double q = d->x[3 * p + a] * d->inv_edge;
        if (!(fabs(q) < (double)(GPU_KEY_OFF - 2))) {
            GPU_ATOMIC_ADD(&d->st->bad_position, 1LL);
            q = 0.0;
        }
        c[a] = (int64_t)floor(q);
    }
    d->key[p] = (uint64_t)gpu_pack_key(c[0], c[1], c[2]);
    d->ord_in[p] = (int32_t)p;
}

/* head[t] = 1 where a new cell starts in the sorted keys. */
GPU_KERNEL(k_cell_heads)
{
    d->head[tid] = (tid == 0 || d->skey[tid] != d->skey[tid - 1]) ? 1 : 0;
}

GPU_KERNEL(k_cell_table)
{
    int64_t t = tid;
    if (t == d->n - 1) {
        d->st->ncells = (long long)d->cellpos[t] + d->head[t];
        d->ufirst[d->cellpos[t] + d->head[t]] = (int32_t)d->n;
    }
    if (d->head[t]) {
        d->ukey[d->cellpos[t]] = d->skey[t];
        d->ufirst[d->cellpos[t]] = (int32_t)t;
    }
}

GPU_KERNEL(k_count) { d->count[tid] = gpu_neighbours(d, tid, NULL); }

GPU_KERNEL(k_slot_total)
{
    (void)tid;
    d->start[d->n] = d->start[d->n - 1] + d->count[d->n - 1];
    d->st->m_new = d->start[d->n];
}

/* Fills the list of i and moves the history of its contacts from the old
 * list (a merge of the two lists sorted by j, as nlist.c). */
GPU_KERNEL(k_fill)
{
    int64_t i = tid;
    int32_t k0 = d->start[i], ke = d->start[i + 1];
    gpu_neighbours(d, i, &d->sj[k0]);
    const int64_t ss = d->ss, os = d->o_ss;
    for (int32_t k = k0; k < ke; k++) {
        /* free slots hold zeroed history, as nlist.c's fresh arrays */
        d->si[k] = (int32_t)i;
        d->inc[k] = 0;
        if (d->sq)
            d->sq[k] = 0.0;
        for (int c = 0; c < 3; c++) {
            if (d->ni)
                d->ni[c * ss + k] = d->nj[c * ss + k] = 0.0;
            if (d->phi)
                d->ncp[c * ss + k] = 0.0;
        }
        if (d->phi)
            d->phi[k] = 0.0;
        if (d->fdp)
            d->fdp[k] = 0.0;
    }
    if (!d->o_start)
        return;
    int32_t k = k0;
    for (int32_t ko = d->o_start[i]; ko < d->o_start[i + 1]; ko++) {
        if (!d->o_inc[ko])
            continue;
        int32_t j = d->o_sj[ko];
        while (k < ke && d->sj[k] < j)
            k++;
        if (k < ke && d->sj[k] == j) {
            d->inc[k] = 1;
            if (d->sq)
                d->sq[k] = d->o_sq[ko];
            if (d->ni)
                for (int c = 0; c < 3; c++) {
                    d->ni[c * ss + k] = d->o_ni[c * os + ko];
                    d->nj[c * ss + k] = d->o_nj[c * os + ko];
                }
            if (d->phi) {
                d->phi[k] = d->o_phi[ko];
                for (int c = 0; c < 3; c++)
                    d->ncp[c * ss + k] = d->o_ncp[c * os + ko];
            }
            if (d->fdp)
                d->fdp[k] = d->o_fdp[ko];
        } else {
            GPU_ATOMIC_MIN(&d->st->lost_key, (long long)((i << 32) | (int64_t)j));
        }
    }
}

GPU_KERNEL(k_rev_keys)
{
    d->rkey[tid] = (uint64_t)d->sj[tid];
    d->rval[tid] = (int32_t)tid;
}

GPU_KERNEL(k_rev_start)
{
    /* rev_start[p] = first position of key p in the sorted keys (p = 0..n) */
    int64_t p = tid, lo = 0, hi = d->m;
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if ((int64_t)d->rskey[mid] < p)
            lo = mid + 1;
        else
            hi = mid;
    }
    d->rev_start[p] = (int32_t)lo;
}

GPU_KERNEL(k_copy_xref)
{
    for (int c = 0; c < 3; c++)
        d->x_ref[3 * tid + c] = d->x[3 * tid + c];
}

