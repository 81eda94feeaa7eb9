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
    ws->shift = 0;
    ws->retime_step = ws->retime_detect = ws->retime_touchdown = -1;
    ws->predicted_sample = -1;
    ws->relax_until = -1;
    ws->predicted_velocity[0] = ws->predicted_velocity[1] = 0.0;
    return WALKOPT_OK;
}

static int finite_all(const double *x, size_t n) {
    size_t i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

int walkopt_lmpc_input_ok(const walkopt_lmpc_input *in, int kn, int step) {
    if (in == NULL || in->footsteps == NULL || in->reference == NULL) return 0;
    if (in->sample < 0 || kn < 0 || kn >= WALKOPT_TICKS) return 0;
    if (in->n_reference != WALKOPT_N_REFERENCE) return 0;
    if (in->n_landed != (step >= 0 ? step : walkopt_known[kn] + 1)) return 0;
    return finite_all(in->com_x, 3) && finite_all(in->com_y, 3) && finite_all(in->swing, 2) &&
           finite_all(in->footsteps, 3 * (size_t)in->n_landed) &&
           finite_all(in->reference, 3 * (size_t)in->n_reference);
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

/* The tick's parameters under a layout (which slots support each horizon sample, the reference
 * rows and swing times of the future footsteps: tables written by the generator from the Python
 * schedule) through walkopt_tick_parameters, the CasADi Function the Python MPC evaluates.
 * Nothing positional is computed here. */
static void tick_parameters(const walkopt_lmpc_input *in, int layout, double *p) {
    const int c = in->n_landed - 1;
    const double *arg[WALKOPT_CASADI_ARG + 1];
    double *res[WALKOPT_CASADI_RES + 1];
    double slots[WALKOPT_SLOTS * 3], w[WALKOPT_TICK_W + 1];
    long long iw[WALKOPT_TICK_IW + 1];
    int s, d;
    for (s = 0; s < WALKOPT_SLOTS; ++s) {
        const double *x =
            s < WALKOPT_LANDED_SLOTS
                ? in->footsteps + 3 * (size_t)(c - WALKOPT_LANDED_SLOTS + 1 + s)
                : in->reference + 3 * (size_t)walkopt_layout_reference_rows[layout][s - WALKOPT_LANDED_SLOTS];
        for (d = 0; d < 3; ++d) slots[s + WALKOPT_SLOTS * d] = x[d];
    }
    arg[0] = in->com_x;
    arg[1] = in->com_y;
    arg[2] = slots;
    arg[3] = in->swing;
    arg[4] = walkopt_layout_share[layout];
    arg[5] = walkopt_layout_yaw_of[layout];
    arg[6] = walkopt_layout_pair[layout];
    arg[7] = walkopt_layout_step_side[layout];
    arg[8] = walkopt_layout_swing_time[layout];
    for (s = 0; s < WALKOPT_TICK_RES; ++s) res[s] = NULL;
    res[WALKOPT_TICK_RES - 1] = p; /* "p": every parameter, stacked */
    walkopt_tick_parameters(arg, res, iw, w, 0);
}

void walkopt_lmpc_parameters(const walkopt_lmpc_input *in, double *p) {
    tick_parameters(in, walkopt_layout_of[in->sample], p);
}

/* The defined command when the QP fails: the last solution shifted to this tick (jerks by the
 * samples elapsed, footsteps by the steps landed), or zero jerk and the reference footsteps of the
 * tick's layout; returns its kind (WALKOPT_FALLBACK_*). */
static int fallback(walkopt_lmpc_workspace *ws, const walkopt_lmpc_input *in, int layout, double *u) {
    const int dk = in->sample - ws->last_sample, dc = in->n_landed - ws->last_landed;
    int i, block, start = 0;
    const int sizes[4] = {WALKOPT_N, WALKOPT_MF, WALKOPT_N, WALKOPT_MF};
    if (ws->last_sample < 0 || dk <= 0 || dk >= WALKOPT_N) {
        for (i = 0; i < WALKOPT_NV; ++i) u[i] = 0.0;
        for (i = 0; i < WALKOPT_MF; ++i) {
            const double *r = in->reference + 3 * (size_t)walkopt_layout_reference_rows[layout][i];
            u[WALKOPT_N + i] = r[0];
            u[2 * WALKOPT_N + WALKOPT_MF + i] = r[1];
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

/* Assemble the tick under ``layout`` into p and solve it into u from the workspace's warm start;
 * on success the next tick's warm start (this active set, the CoP rows moved one sample earlier)
 * goes to next_warm. Returns a WQP_* status; *iterations grows by the solver's. */
static int solve_tick(walkopt_lmpc_workspace *ws, const walkopt_lmpc_input *in, int layout,
                      int phase, int relaxed, double *p, double *u, int *next_warm, int *n_next,
                      int *iterations) {
    const double *arg[WALKOPT_CASADI_ARG + 1];
    double *res[WALKOPT_CASADI_RES + 1];
    wqp_qp qp;
    int status, i;
    int (*const_data)(const double **, double **, long long *, double *, int);
    const int *G_row, *G_col;
    const double *G_val, *row_scale;
    tick_parameters(in, layout, p);
    for (i = 0; i < WALKOPT_N_INPUTS; ++i) arg[i] = p + walkopt_param_start[i];
    res[0] = ws->g;
    res[1] = ws->lba;
    res[2] = ws->uba;
    /* the QP variant: nominal, or the relaxed footstep weight (its g, J and G tables; same A) */
    const_data = walkopt_qp_data;
    qp.J = walkopt_J;
    qp.J_end = walkopt_J_end;
    G_row = walkopt_G_row[phase < 0 ? 0 : phase];
    G_col = walkopt_G_col;
    G_val = walkopt_G_val;
    row_scale = walkopt_row_scale[phase < 0 ? 0 : phase];
#if WALKOPT_RELAXED
    if (relaxed) {
        const_data = walkopt_qp_data_relaxed;
        qp.J = walkopt_J_relaxed;
        qp.J_end = walkopt_J_end_relaxed;
        G_row = walkopt_G_row_relaxed[phase < 0 ? 0 : phase];
        G_col = walkopt_G_col_relaxed;
        G_val = walkopt_G_val_relaxed;
        row_scale = walkopt_row_scale_relaxed[phase < 0 ? 0 : phase];
    }
#else
    (void)relaxed;
#endif
    if (const_data(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) return WQP_BAD_INPUT;
    qp.n = WALKOPT_NV;
    qp.m = WALKOPT_NR;
    qp.g = ws->g;
    qp.A = NULL;
    qp.lb = ws->lba;
    qp.ub = ws->uba;
    qp.G = NULL;
    if (phase_matches(p, phase)) { /* this tick's A is the phase's: its tables serve */
        qp.G_row = G_row;
        qp.G_col = G_col;
        qp.G_val = G_val;
        qp.row_scale = row_scale;
        qp.A_row = walkopt_A_row[phase];
        qp.A_col = walkopt_A_col;
        qp.A_val = walkopt_A_val;
    } else { /* A from CasADi (structural nonzeros), the columns of G formed as needed */
        res[0] = ws->A;
        if (walkopt_qp_matrix(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) return WQP_BAD_INPUT;
        if (!compress(ws)) return WQP_BAD_INPUT;
        qp.G_row = qp.G_col = NULL;
        qp.G_val = NULL;
        qp.row_scale = NULL;
        qp.A_row = ws->A_row;
        qp.A_col = ws->A_col;
        qp.A_val = ws->A_val;
    }
    status = wqp_solve(&qp, &ws->qp, ws->qp_doubles, ws->qp_ints, ws->warm, ws->n_warm, u);
    *iterations += ws->qp.iterations;
    if (status == WQP_SOLVED) {
        const int *active = wqp_active(ws->qp_ints);
        *n_next = 0;
        for (i = 0; i < ws->qp.n_active; ++i) {
            const int con = active[i], row = con / 2;
            if (row >= WALKOPT_COP_ROWS) {
                next_warm[(*n_next)++] = con;
            } else if (row >= WALKOPT_ROWS_PER_SAMPLE) {
                next_warm[(*n_next)++] = con - 2 * WALKOPT_ROWS_PER_SAMPLE;
            }
        }
    }
    return status;
}

#if WALKOPT_ADAPTIVE_TIMING
/* The full cost (15) of solution u under parameters p, constant terms included. */
static double tick_cost(walkopt_lmpc_workspace *ws, int relaxed, const double *u, const double *p) {
    const double *arg[WALKOPT_CASADI_ARG + 1];
    double *res[WALKOPT_CASADI_RES + 1];
    double f = 0.0;
    arg[0] = u;
    arg[1] = p;
    res[0] = &f;
#if WALKOPT_RELAXED
    if (relaxed) {
        walkopt_cost_relaxed(arg, res, ws->casadi_iw, ws->casadi_w, 0);
        return f;
    }
#else
    (void)relaxed;
#endif
    walkopt_cost(arg, res, ws->casadi_iw, ws->casadi_w, 0);
    return f;
}

/* The layout of the tick at nominal sample kn with footstep j landing at nominal sample s (-1:
 * none in the tables). */
static int candidate_layout(int kn, int j, int s) {
    int e;
    for (e = walkopt_candidate_start[kn]; e < walkopt_candidate_start[kn + 1]; ++e)
        if (walkopt_candidate_step[e] == j && walkopt_candidate_touchdown[e] == s)
            return walkopt_candidate_layout[e];
    return -1;
}
#endif

int walkopt_lmpc_step(walkopt_lmpc_workspace *ws, const walkopt_lmpc_input *in,
                      walkopt_lmpc_output *out) {
    int status, i, kn, c, layout, shift, step, detect, touchdown, chosen, relax_until, relaxed;
    int n_next = 0;
    int iterations = 0, kind = WALKOPT_FALLBACK_NONE;
    if (ws == NULL || in == NULL || out == NULL)
        return WALKOPT_BAD_INPUT;
    /* The timing as this tick finds it: the nominal one delayed by `shift` samples, and the
     * footstep `step` (re-timed after a push) landing at `touchdown`; once it has landed, its
     * delay moves every later phase. */
    shift = ws->shift;
    step = ws->retime_step;
    detect = ws->retime_detect;
    touchdown = ws->retime_touchdown;
    relax_until = ws->relax_until;
    if (step >= 0 && in->sample >= touchdown) {
        shift += touchdown - (walkopt_touchdown[step] + ws->shift);
        step = -1;
    }
    kn = in->sample - shift; /* the nominal sample of this tick */
    if (!walkopt_lmpc_input_ok(in, kn, step)) return WALKOPT_BAD_INPUT;
    c = in->n_landed - 1;
#if WALKOPT_DETECT_PUSH
    /* a push: the CoM velocity off the last plan's prediction; the footstep weight relaxed for
     * the next WALKOPT_RELAX_STEPS touchdowns, the next footstep may be re-timed */
    if (ws->predicted_sample == in->sample &&
        (fabs(in->com_x[1] - ws->predicted_velocity[0]) > WALKOPT_PUSH_DETECTION ||
         fabs(in->com_y[1] - ws->predicted_velocity[1]) > WALKOPT_PUSH_DETECTION)) {
        relax_until = c + 1 + WALKOPT_RELAX_STEPS;
#if WALKOPT_ADAPTIVE_TIMING
        if (c + 1 < WALKOPT_N_FOOTSTEPS) {
            if (step != c + 1) {
                step = c + 1;
                touchdown = walkopt_touchdown[step] + shift;
            }
            detect = in->sample;
        }
#endif
    }
#endif
    relaxed = WALKOPT_RELAXED && c + 1 < relax_until;
    layout = walkopt_layout_of[kn];
#if WALKOPT_ADAPTIVE_TIMING
    if (step >= 0 && touchdown != walkopt_touchdown[step] + shift) {
        layout = candidate_layout(kn, step, touchdown - shift);
        if (layout < 0) return WALKOPT_BAD_INPUT; /* the horizon has no slot for it */
    }
#endif
    if (ws->last_sample != in->sample - 1) ws->n_warm = 0;
    status = solve_tick(ws, in, layout, walkopt_phase_of[kn], relaxed, ws->param, ws->u,
                        ws->next_warm, &n_next, &iterations);
    if (status == WQP_BAD_INPUT) return WALKOPT_BAD_INPUT; /* NaN from the data: out untouched */
    chosen = touchdown;
#if WALKOPT_ADAPTIVE_TIMING
    if (step >= 0) { /* the other touchdown samples, in order; the lowest cost (15) wins */
        double best = status == WQP_SOLVED ? tick_cost(ws, relaxed, ws->u, ws->param) : HUGE_VAL;
        int e, n_cand = 0;
        for (e = walkopt_candidate_start[kn]; e < walkopt_candidate_start[kn + 1]; ++e) {
            const int s = walkopt_candidate_touchdown[e] + shift;
            double f;
            int st;
            if (walkopt_candidate_step[e] != step || s == touchdown ||
                s < detect + WALKOPT_REACTION_SAMPLES || !walkopt_candidate_fits[e])
                continue;
            st = solve_tick(ws, in, walkopt_candidate_layout[e], walkopt_phase_of[kn], relaxed,
                            ws->cand_param, ws->cand_u, ws->cand_warm, &n_cand, &iterations);
            if (st == WQP_BAD_INPUT) return WALKOPT_BAD_INPUT;
            if (st == WQP_SOLVED && (f = tick_cost(ws, relaxed, ws->cand_u, ws->cand_param)) < best) {
                best = f;
                chosen = s;
                layout = walkopt_candidate_layout[e];
                status = WQP_SOLVED;
                for (i = 0; i < WALKOPT_NP; ++i) ws->param[i] = ws->cand_param[i];
                for (i = 0; i < WALKOPT_NV; ++i) ws->u[i] = ws->cand_u[i];
                for (i = 0; i < n_cand; ++i) ws->next_warm[i] = ws->cand_warm[i];
                n_next = n_cand;
            }
        }
    }
#endif
    if (status != WQP_SOLVED) {
        kind = fallback(ws, in, layout, ws->u);
    } else {
        for (i = 0; i < n_next; ++i) ws->warm[i] = ws->next_warm[i];
        ws->n_warm = n_next;
        for (i = 0; i < WALKOPT_NV; ++i) ws->last_u[i] = ws->u[i];
        ws->last_sample = in->sample;
        ws->last_landed = in->n_landed;
    }
    ws->shift = shift;
    ws->retime_step = step;
    ws->retime_detect = detect;
    ws->retime_touchdown = chosen;
    ws->relax_until = relax_until;
#if WALKOPT_DETECT_PUSH
    { /* the CoM velocity this command predicts at the next sample */
        const double *arg[WALKOPT_CASADI_ARG + 1];
        double *res[WALKOPT_CASADI_RES + 1];
        arg[0] = ws->u;
        for (i = 0; i < WALKOPT_N_INPUTS; ++i) arg[i + 1] = ws->param + walkopt_param_start[i];
        res[0] = ws->predicted_velocity;
        walkopt_next_velocity(arg, res, ws->casadi_iw, ws->casadi_w, 0);
        ws->predicted_sample = in->sample + 1;
    }
#endif
    for (i = 0; i < WALKOPT_NV; ++i) out->u[i] = ws->u[i];
    out->iterations = iterations;
    out->fallback = kind;
    out->jerk[0] = out->u[0];
    out->jerk[1] = out->u[WALKOPT_N + WALKOPT_MF];
    for (i = 0; i < WALKOPT_M; ++i) {
#if WALKOPT_MF
        out->footsteps[i][0] = out->u[WALKOPT_N + i];
        out->footsteps[i][1] = out->u[2 * WALKOPT_N + WALKOPT_MF + i];
#else /* the fixed scheme: the footsteps are the reference's */
        const double *r = in->reference + 3 * (size_t)walkopt_layout_reference_rows[layout][i];
        out->footsteps[i][0] = r[0];
        out->footsteps[i][1] = r[1];
#endif
    }
    if (c + 1 < WALKOPT_N_FOOTSTEPS) {
        out->liftoff = walkopt_liftoff[c + 1] + shift;
        out->touchdown = step == c + 1 ? chosen : walkopt_touchdown[c + 1] + shift;
    } else {
        out->liftoff = out->touchdown = -1;
    }
    return status == WQP_SOLVED ? WALKOPT_OK : (status == WQP_INFEASIBLE ? WALKOPT_INFEASIBLE : WALKOPT_MAX_ITER);
}
