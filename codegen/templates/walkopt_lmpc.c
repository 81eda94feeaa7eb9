/* walkopt_lmpc: one MPC tick in C99. See walkopt_lmpc.h. Never edited by hand in a generated
 * directory: this file is a template of walkopt's codegen/ and the tables it includes are generated. */
#include "walkopt_lmpc.h"

#include <math.h>
#include <stddef.h>

#include "walkopt_qp_data.h"

unsigned long walkopt_lmpc_workspace_size(void) { return (unsigned long)sizeof(walkopt_lmpc_workspace); }

int walkopt_lmpc_init(walkopt_lmpc_workspace *ws) {
    if (ws == NULL) return WALKOPT_BAD_INPUT;
    if (wqp_init(&ws->qp, WALKOPT_NV, WALKOPT_NR) != WQP_SOLVED) return WALKOPT_BAD_INPUT;
    ws->n_warm = 0;
    ws->last_sample = -1;
    ws->last_landed = -1;
    return WALKOPT_OK;
}

/* Reference footstep j (x, y, yaw): past the end, the last two repeat (steps in place). */
static const double *reference_step(const walkopt_lmpc_input *in, int j) {
    if (j >= in->n_reference) j = in->n_reference - 2 + (j - in->n_reference) % 2;
    return in->reference + 3 * (size_t)j;
}

/* Side (+1 left, -1 right) of footstep j, as the reference stores it (its copy past the end). */
static double side_of(const walkopt_lmpc_input *in, int j) {
    if (j >= in->n_reference) j = in->n_reference - 2 + (j - in->n_reference) % 2;
    return (j % 2) ? 1.0 : -1.0;
}

/* Position and yaw of footstep j: landed (j <= c) or planned. */
static const double *footstep(const walkopt_lmpc_input *in, int j) {
    return j < in->n_landed ? in->footsteps + 3 * (size_t)j : reference_step(in, j);
}

/* Offsets to add to the sole's edges so that the polygon around the midpoint holds two parallel
 * feet v apart (foot frame): |n_e . v| / 2 when the sole has edges parallel to v on both sides,
 * else 0 (the sole around the midpoint is inside the hull). Same rule as geometry/sole.py. */
static void double_support_extension(const double v[2], double ext[WALKOPT_V]) {
    const double norm = sqrt(v[0] * v[0] + v[1] * v[1]);
    int e, pos = 0, neg = 0;
    for (e = 0; e < WALKOPT_V; ++e) ext[e] = 0.0;
    if (norm < 1e-12) return;
    for (e = 0; e < WALKOPT_V; ++e) {
        const double *n = walkopt_sole_normals + 2 * e;
        double along = (n[0] * v[0] + n[1] * v[1]) / norm;
        double side = (-n[0] * v[1] + n[1] * v[0]) / norm;
        if (fabs(along) < 1e-9) {
            if (side > 0) pos = 1;
            if (side < 0) neg = 1;
        }
    }
    if (!(pos && neg)) return;
    for (e = 0; e < WALKOPT_V; ++e) {
        const double *n = walkopt_sole_normals + 2 * e;
        ext[e] = fabs(n[0] * v[0] + n[1] * v[1]) / 2.0;
    }
}

static int finite_all(const double *x, size_t n) {
    size_t i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* 1 when the parameters A depends on equal those of the sample's phase table (its G is then
 * exactly A H^-1 A' for this tick's A, up to rounding). */
static int phase_matches(const double *p, int phase) {
    int i;
    if (phase < 0) return 0;
    for (i = 0; i < WALKOPT_N_KEY; ++i)
        if (p[walkopt_key_index[i]] != walkopt_phase_key[(size_t)phase * WALKOPT_N_KEY + i]) return 0;
    return 1;
}

/* A's numeric nonzeros by row, from its structural ones (the yaws at zero leave half of them 0);
 * 0 if one is not finite (inputs so large that A overflows). */
static int compress(walkopt_lmpc_workspace *ws) {
    int i, k, nnz = 0;
    for (i = 0; i < WALKOPT_NR; ++i) {
        ws->A_row[2 * i] = nnz;
        for (k = walkopt_A_struct_start[i]; k < walkopt_A_struct_start[i + 1]; ++k) {
            if (!isfinite(ws->A[k])) return 0;
            if (ws->A[k] != 0.0) {
                ws->A_col[nnz] = walkopt_A_struct_col[k];
                ws->A_val[nnz++] = ws->A[k];
            }
        }
        ws->A_row[2 * i + 1] = nnz;
    }
    return 1;
}

void walkopt_lmpc_parameters(const walkopt_lmpc_input *in, double *p) {
    const int k = in->sample, c = in->n_landed - 1;
    double *x_hat = p + WALKOPT_P_X_HAT, *y_hat = p + WALKOPT_P_Y_HAT;
    double *offset = p + WALKOPT_P_SUPPORT_OFFSET, *weights = p + WALKOPT_P_SUPPORT_WEIGHTS;
    double *theta = p + WALKOPT_P_SUPPORT_THETA, *theta_w = p + WALKOPT_P_SUPPORT_THETA_WEIGHTS;
    double *bounds = p + WALKOPT_P_SUPPORT_OFFSETS, *ref = p + WALKOPT_P_FOOTSTEP_REF;
    double *ref_theta = p + WALKOPT_P_FOOTSTEP_THETA, *side = p + WALKOPT_P_STEP_SIDE;
    double *prev = p + WALKOPT_P_PREVIOUS_FOOT, *prev_theta = p + WALKOPT_P_PREVIOUS_THETA;
    double *origin = p + WALKOPT_P_SWING_ORIGIN, *swing_time = p + WALKOPT_P_SWING_TIME;
    int i, l, e, s;
    for (i = 0; i < WALKOPT_NP; ++i) p[i] = 0.0;
    for (i = 0; i < 3; ++i) {
        x_hat[i] = in->com_x[i];
        y_hat[i] = in->com_y[i];
    }
    for (i = 0; i < WALKOPT_N; ++i) {
        const int sample = k + 1 + i;
        const int a = walkopt_support[sample][0], b = walkopt_support[sample][1];
        const int count = b < 0 ? 1 : 2;
        const double share = 1.0 / count;
        const int feet[2] = {a, b};
        double yaw;
        for (s = 0; s < count; ++s) {
            const int j = feet[s];
            if (j <= c) {
                offset[i] += share * in->footsteps[3 * j];
                offset[WALKOPT_N + i] += share * in->footsteps[3 * j + 1];
            } else {
                weights[(j - c - 1) * WALKOPT_N + i] += share;
            }
        }
        yaw = footstep(in, a)[2];
        theta[i] = yaw;
        if (a > c) theta_w[(a - c - 1) * WALKOPT_N + i] = 1.0;
        for (e = 0; e < WALKOPT_V; ++e)
            bounds[e * WALKOPT_N + i] = walkopt_sole_offsets[e] - WALKOPT_MARGIN;
        if (count == 2) {
            const double *pa = footstep(in, a), *pb = footstep(in, b);
            const double dx = pb[0] - pa[0], dy = pb[1] - pa[1];
            double v[2], ext[WALKOPT_V];
            v[0] = cos(yaw) * dx + sin(yaw) * dy;
            v[1] = -sin(yaw) * dx + cos(yaw) * dy;
            double_support_extension(v, ext);
            for (e = 0; e < WALKOPT_V; ++e) bounds[e * WALKOPT_N + i] += ext[e];
        }
    }
    for (l = 0; l < WALKOPT_M; ++l) {
        const int j = c + 1 + l;
        const double *r = reference_step(in, j);
        ref[l] = r[0];
        ref[WALKOPT_M + l] = r[1];
        ref_theta[l] = r[2];
        side[l] = side_of(in, j);
        if (j >= WALKOPT_N_FOOTSTEPS) {
            swing_time[l] = WALKOPT_N_SINGLE * WALKOPT_T;
        } else {
            const int start = k > walkopt_liftoff[j] ? k : walkopt_liftoff[j];
            swing_time[l] = (walkopt_touchdown[j] - start) * WALKOPT_T;
        }
    }
    prev[0] = in->footsteps[3 * c];
    prev[1] = in->footsteps[3 * c + 1];
    prev_theta[0] = in->footsteps[3 * c + 2];
    origin[0] = in->swing[0];
    origin[1] = in->swing[1];
}

/* The defined command when the QP fails: the last solution shifted to this tick (jerks by the
 * samples elapsed, footsteps by the steps landed), or zero jerk and the reference footsteps. */
/* The defined command of a failed solve; returns its kind (WALKOPT_FALLBACK_*). */
static int fallback(walkopt_lmpc_workspace *ws, const walkopt_lmpc_input *in, double *u) {
    const int dk = in->sample - ws->last_sample, dc = in->n_landed - ws->last_landed;
    int i, block, start = 0;
    const int sizes[4] = {WALKOPT_N, WALKOPT_M, WALKOPT_N, WALKOPT_M};
    if (ws->last_sample < 0 || dk <= 0 || dk >= WALKOPT_N) {
        for (i = 0; i < WALKOPT_NV; ++i) u[i] = 0.0;
        for (i = 0; i < WALKOPT_M; ++i) {
            const double *r = reference_step(in, in->n_landed + i);
            u[WALKOPT_N + i] = r[0];
            u[2 * WALKOPT_N + WALKOPT_M + i] = r[1];
        }
        return WALKOPT_FALLBACK_REFERENCE;
    }
    for (block = 0; block < 4; ++block) {
        const int n = sizes[block], shift = (block % 2 == 0) ? dk : dc;
        for (i = 0; i < n; ++i) {
            const int from = i + shift < n ? i + shift : n - 1;
            u[start + i] = ws->last_u[start + from];
        }
        start += n;
    }
    return WALKOPT_FALLBACK_SHIFTED;
}

int walkopt_lmpc_step(walkopt_lmpc_workspace *ws, const walkopt_lmpc_input *in,
                      walkopt_lmpc_output *out) {
    const double *arg[WALKOPT_CASADI_ARG + 1];
    double *res[WALKOPT_CASADI_RES + 1];
    wqp_qp qp;
    int status, i, phase, kind = WALKOPT_FALLBACK_NONE;
    if (ws == NULL || in == NULL || out == NULL || in->footsteps == NULL || in->reference == NULL)
        return WALKOPT_BAD_INPUT;
    if (in->sample < 0 || in->sample >= WALKOPT_TICKS) return WALKOPT_BAD_INPUT;
    if (in->n_reference < 2 || in->n_reference > WALKOPT_MAX_REFERENCE) return WALKOPT_BAD_INPUT;
    if (in->n_landed != walkopt_known[in->sample] + 1) return WALKOPT_BAD_INPUT;
    if (!finite_all(in->com_x, 3) || !finite_all(in->com_y, 3) || !finite_all(in->swing, 2) ||
        !finite_all(in->footsteps, 3 * (size_t)in->n_landed) ||
        !finite_all(in->reference, 3 * (size_t)in->n_reference))
        return WALKOPT_BAD_INPUT;
    walkopt_lmpc_parameters(in, ws->param);
    for (i = 0; i < WALKOPT_CASADI_ARG; ++i) arg[i] = ws->param + walkopt_param_start[i];
    res[0] = ws->g;
    res[1] = ws->lba;
    res[2] = ws->uba;
    if (walkopt_qp_data(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) return WALKOPT_BAD_INPUT;
    phase = walkopt_phase_of[in->sample];
    qp.n = WALKOPT_NV;
    qp.m = WALKOPT_NR;
    qp.J = walkopt_J;
    qp.J_end = walkopt_J_end;
    qp.g = ws->g;
    qp.A = NULL;
    qp.lb = ws->lba;
    qp.ub = ws->uba;
    if (phase_matches(ws->param, phase)) { /* this tick's A is the phase's: its tables serve */
        qp.G = NULL;
        qp.G_row = walkopt_G_row[phase];
        qp.G_col = walkopt_G_col;
        qp.G_val = walkopt_G_val;
        qp.row_scale = walkopt_row_scale[phase];
        qp.A_row = walkopt_A_row[phase];
        qp.A_col = walkopt_A_col;
        qp.A_val = walkopt_A_val;
    } else { /* A from CasADi (structural nonzeros), the columns of G formed as needed */
        res[0] = ws->A;
        if (walkopt_qp_matrix(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) return WALKOPT_BAD_INPUT;
        if (!compress(ws)) return WALKOPT_BAD_INPUT;
        qp.G = NULL;
        qp.G_row = qp.G_col = NULL;
        qp.G_val = NULL;
        qp.row_scale = NULL;
        qp.A_row = ws->A_row;
        qp.A_col = ws->A_col;
        qp.A_val = ws->A_val;
    }
    if (ws->last_sample != in->sample - 1) ws->n_warm = 0;
    status = wqp_solve(&qp, &ws->qp, ws->qp_doubles, ws->qp_ints, ws->warm, ws->n_warm, ws->u);
    if (status == WQP_BAD_INPUT) return WALKOPT_BAD_INPUT; /* NaN from the data: out untouched */
    if (status != WQP_SOLVED) {
        kind = fallback(ws, in, ws->u);
    } else {
        /* next warm start: this active set, the CoP rows moved one sample earlier */
        const int *active = wqp_active(ws->qp_ints);
        ws->n_warm = 0;
        for (i = 0; i < ws->qp.n_active; ++i) {
            const int con = active[i], row = con / 2;
            if (row >= WALKOPT_COP_ROWS) {
                ws->warm[ws->n_warm++] = con;
            } else if (row >= WALKOPT_ROWS_PER_SAMPLE) {
                ws->warm[ws->n_warm++] = con - 2 * WALKOPT_ROWS_PER_SAMPLE;
            }
        }
        for (i = 0; i < WALKOPT_NV; ++i) ws->last_u[i] = ws->u[i];
        ws->last_sample = in->sample;
        ws->last_landed = in->n_landed;
    }
    for (i = 0; i < WALKOPT_NV; ++i) out->u[i] = ws->u[i];
    out->iterations = ws->qp.iterations;
    out->fallback = kind;
    out->jerk[0] = out->u[0];
    out->jerk[1] = out->u[WALKOPT_N + WALKOPT_M];
    for (i = 0; i < WALKOPT_M; ++i) {
        out->footsteps[i][0] = out->u[WALKOPT_N + i];
        out->footsteps[i][1] = out->u[2 * WALKOPT_N + WALKOPT_M + i];
    }
    return status == WQP_SOLVED ? WALKOPT_OK : (status == WQP_INFEASIBLE ? WALKOPT_INFEASIBLE : WALKOPT_MAX_ITER);
}
