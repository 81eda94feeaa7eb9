/* walkopt_loop: a closed-loop run in C99. See walkopt_loop.h. A template of walkopt's codegen/,
 * never edited in a generated directory; each step mirrors walkopt/simulation/closed_loop.py and
 * walkopt/simulation/metrics.py (judge_fall), the references it is tested against. */
#include "walkopt_loop.h"

#include <math.h>
#include <stddef.h>
#include <time.h>

unsigned long walkopt_loop_state_size(void) { return (unsigned long)sizeof(walkopt_loop_state); }

static int finite_n(const double *x, int n) {
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* Exact LIPM (1)-(3) over dt under constant jerk, both axes, on (pos, vel, acc) x (x, y) stored
 * row-major; out may be x. Rounded as LIPM.step's A @ x + B jerk is by numpy (OpenBLAS's kernels
 * accumulate A @ x with fused multiply-adds, then B jerk is added), A and B from pow as Python's **
 * gives them: bit for bit the Python loop's state on such machines, within rounding elsewhere. */
static void lipm_step(const double *x, const double *jerk, double dt, double *out) {
    const double a2 = pow(dt, 2) / 2, b0 = pow(dt, 3) / 6, b1 = pow(dt, 2) / 2;
    int axis;
    for (axis = 0; axis < 2; ++axis) {
        const double p = x[axis], v = x[2 + axis], a = x[4 + axis], j = jerk[axis];
        out[axis] = fma(a2, a, fma(dt, v, p)) + b0 * j;
        out[2 + axis] = fma(dt, a, v) + b1 * j;
        out[4 + axis] = a + dt * j;
    }
}

/* Keep (t, code) when it comes before the event kept: earlier, or as early and first by code. */
static void note_event(walkopt_loop_state *st, int code, double t, double value) {
    if (st->event == WALKOPT_EVENT_NONE || t < st->event_time ||
        (t == st->event_time && code < st->event)) {
        st->event = code;
        st->event_time = t;
        st->event_value = value;
    }
}

/* The support polygon of footsteps a (and b >= 0): the convex hull (monotone chain, the rule of
 * geometry.sole.convex_hull) of their soles, as outward unit normals and offsets. */
static void support_hull(const walkopt_loop_config *cfg, walkopt_loop_state *st, int a, int b) {
    double pts[2 * WALKOPT_V][2], hull[4 * WALKOPT_V][2];
    int feet[2], n_feet = b < 0 ? 1 : 2, n = 0, f, i, j, h = 0, lower;
    feet[0] = a;
    feet[1] = b;
    for (f = 0; f < n_feet; ++f) {
        const double *p = st->feet[feet[f]], c = cos(p[2]), s = sin(p[2]);
        for (i = 0; i < WALKOPT_V; ++i) {
            const double vx = cfg->sole[2 * i], vy = cfg->sole[2 * i + 1];
            pts[n][0] = p[0] + (c * vx + -s * vy);
            pts[n][1] = p[1] + (s * vx + c * vy);
            ++n;
        }
    }
    for (i = 1; i < n; ++i) { /* sort by (x, y) */
        double px = pts[i][0], py = pts[i][1];
        for (j = i - 1; j >= 0 && (pts[j][0] > px || (pts[j][0] == px && pts[j][1] > py)); --j) {
            pts[j + 1][0] = pts[j][0];
            pts[j + 1][1] = pts[j][1];
        }
        pts[j + 1][0] = px;
        pts[j + 1][1] = py;
    }
    for (lower = 1; lower >= 0; --lower) { /* lower chain, then the upper one */
        const int start = h;
        for (i = 0; i < n; ++i) {
            const double *p = lower ? pts[i] : pts[n - 1 - i];
            while (h - start >= 2 &&
                   (hull[h - 1][0] - hull[h - 2][0]) * (p[1] - hull[h - 2][1]) -
                           (hull[h - 1][1] - hull[h - 2][1]) * (p[0] - hull[h - 2][0]) <=
                       1e-15)
                --h;
            hull[h][0] = p[0];
            hull[h][1] = p[1];
            ++h;
        }
        --h; /* each chain's last point starts the other */
    }
    for (i = 0; i < h; ++i) {
        const double ex = hull[(i + 1) % h][0] - hull[i][0], ey = hull[(i + 1) % h][1] - hull[i][1];
        const double len = sqrt(ex * ex + ey * ey);
        st->hull_normal[i][0] = ey / len;
        st->hull_normal[i][1] = -ex / len;
        st->hull_offset[i] = st->hull_normal[i][0] * hull[i][0] + st->hull_normal[i][1] * hull[i][1];
    }
    st->hull_a = a;
    st->hull_b = b;
    st->hull_n = h;
}

/* Signed distance [m] of the true CoP of fine instant n of tick k to the true support (as
 * metrics.fine_supports: the sample's support at a sample, the interval's between samples). */
static double sole_distance(const walkopt_loop_config *cfg, walkopt_loop_state *st, int k, int n,
                            double com[3][2]) {
    const double h_g = WALKOPT_COM_HEIGHT / WALKOPT_GRAVITY;
    const double z[2] = {com[0][0] - h_g * com[2][0], com[0][1] - h_g * com[2][1]};
    const int *s = walkopt_support[n == cfg->n_sub ? k + 1 : k], *next = walkopt_support[k + 1];
    int a = s[0], b = s[1], i;
    double worst;
    if (n != 0 && n != cfg->n_sub && !(s[0] == next[0] && s[1] == next[1]) && s[1] < 0) {
        b = next[1] >= 0 ? next[1] : next[0]; /* between two single supports: both feet */
    }
    if (b >= st->n_landed) b = -1;
    if (a >= st->n_landed) {
        a = b;
        b = -1;
    }
    if (a < 0) return -INFINITY; /* no landed foot supports it (not reached in a walk) */
    if (a != st->hull_a || b != st->hull_b) support_hull(cfg, st, a, b);
    worst = -INFINITY;
    for (i = 0; i < st->hull_n; ++i) {
        const double d = (z[0] * st->hull_normal[i][0] + z[1] * st->hull_normal[i][1]) -
                         st->hull_offset[i];
        if (d > worst) worst = d;
    }
    return worst;
}

static int check_config(const walkopt_loop_config *cfg, const walkopt_loop_record *rec) {
#if defined(WALKOPT_ADAPTIVE_TIMING) && WALKOPT_ADAPTIVE_TIMING
    /* this loop follows the tables' fixed timing; a C MPC that re-times touchdowns needs a plant
     * that follows out->touchdown (the Python loop does) */
    return 0;
#endif
    if (cfg == NULL || cfg->reference == NULL) return 0;
    if (cfg->n_reference != WALKOPT_N_REFERENCE) return 0; /* the generated layouts' count */
    if (!finite_n(cfg->com_x, 3) || !finite_n(cfg->com_y, 3) || !finite_n(&cfg->feet[0][0], 6) ||
        !finite_n(cfg->swing, 2) || !finite_n(cfg->reference, 3 * cfg->n_reference))
        return 0;
    if (cfg->n_sub < 1 || cfg->n_sub > WALKOPT_LOOP_MAX_SUB) return 0;
    if (!(cfg->fall_distance >= 0 && cfg->fall_distance < INFINITY)) return 0;
    if (cfg->push_sample < -1 || cfg->push_sample >= WALKOPT_TICKS) return 0;
    if (cfg->push_sample >= 0) {
        if (cfg->push_index < 0 || cfg->push_index >= cfg->n_sub) return 0;
        if (!(cfg->push_offset >= 0 && cfg->push_offset <= WALKOPT_T)) return 0;
        if (!finite_n(cfg->push_dv, 2)) return 0;
    }
    if (cfg->judge != 0 && cfg->judge != 1) return 0;
    if (cfg->judge) {
        if (cfg->sole == NULL || !finite_n(cfg->sole, 2 * WALKOPT_V)) return 0;
        if (!(cfg->sole_tolerance >= 0 && cfg->sole_tolerance < INFINITY)) return 0;
        if (cfg->check_sample < -1 || cfg->check_sample > WALKOPT_TICKS) return 0;
        if (cfg->check_sample >= 0 && !finite_n(cfg->check_com, 2)) return 0;
        if (!(cfg->return_tolerance >= 0 && cfg->return_tolerance < INFINITY)) return 0;
    }
    if (rec != NULL) {
        if (rec->states == NULL || rec->jerks == NULL || rec->planned == NULL ||
            rec->fine_time == NULL || rec->fine_com == NULL || rec->fine_swing == NULL ||
            rec->fine_step == NULL)
            return 0;
        if (rec->fine_capacity < WALKOPT_TICKS * cfg->n_sub + 1) return 0;
    }
    return 1;
}

static void record_state(walkopt_loop_record *rec, int k, double x[3][2]) {
    int i;
    if (rec == NULL) return;
    for (i = 0; i < 3; ++i) {
        rec->states[6 * k + 2 * i] = x[i][0];
        rec->states[6 * k + 2 * i + 1] = x[i][1];
    }
}

/* The return check of judge_fall at sample k (the state at k is known). */
static void check_return(const walkopt_loop_config *cfg, walkopt_loop_state *st, int k) {
    double dx, dy, gap;
    if (!cfg->judge || cfg->check_sample != k) return;
    dx = st->x[0][0] - cfg->check_com[0];
    dy = st->x[0][1] - cfg->check_com[1];
    gap = sqrt(dx * dx + dy * dy);
    if (gap > cfg->return_tolerance) note_event(st, WALKOPT_EVENT_NOT_RECOVERED, k * WALKOPT_T, gap);
}

int walkopt_loop_start(const walkopt_loop_config *cfg, walkopt_loop_state *st,
                       walkopt_loop_record *rec) {
    int i;
    if (st == NULL || !check_config(cfg, rec)) return WALKOPT_BAD_INPUT;
    if (walkopt_lmpc_init(&st->mpc) != WALKOPT_OK) return WALKOPT_BAD_INPUT;
    st->sample = 0;
    st->finished = 0;
    for (i = 0; i < 3; ++i) {
        st->x[i][0] = cfg->com_x[i];
        st->x[i][1] = cfg->com_y[i];
    }
    for (i = 0; i < 3; ++i) {
        st->feet[0][i] = cfg->feet[0][i];
        st->feet[1][i] = cfg->feet[1][i];
    }
    st->touchdown_time[0] = st->touchdown_time[1] = 0.0;
    st->n_landed = 2;
    st->swing[0] = cfg->swing[0];
    st->swing[1] = cfg->swing[1];
    st->n_ticks = st->n_fine = 0;
    st->failure_sample = st->failure_status = st->failure_fallback = -1;
    st->diverged_sample = -1;
    st->event = WALKOPT_EVENT_NONE;
    st->event_time = st->event_value = 0.0;
    st->hull_a = st->hull_b = -2;
    st->hull_n = 0;
    record_state(rec, 0, st->x);
    check_return(cfg, st, 0);
    return WALKOPT_OK;
}

/* One tick k = st->sample; returns 0 when the run is over after it. */
static int tick(const walkopt_loop_config *cfg, walkopt_loop_state *st, walkopt_loop_record *rec) {
    const int k = st->sample, c = st->n_landed - 1;
    const double T = WALKOPT_T, h = WALKOPT_T / cfg->n_sub;
    walkopt_lmpc_input in;
    walkopt_lmpc_output out;
    double target[2], target_theta, dist = INFINITY;
    int i, n, status, touchdown, liftoff, n_fine, pushed_now, j;
    clock_t start = 0;
    if (k == cfg->push_sample && cfg->push_index == 0) { /* at a sample: before its decision */
        st->x[1][0] += cfg->push_dv[0];
        st->x[1][1] += cfg->push_dv[1];
        record_state(rec, k, st->x);
    }
    in.sample = k;
    for (i = 0; i < 3; ++i) {
        in.com_x[i] = st->x[i][0];
        in.com_y[i] = st->x[i][1];
    }
    in.footsteps = &st->feet[0][0];
    in.n_landed = st->n_landed;
    in.swing[0] = st->swing[0];
    in.swing[1] = st->swing[1];
    in.reference = cfg->reference;
    in.n_reference = cfg->n_reference;
    out.fallback = WALKOPT_FALLBACK_NONE;
    if (rec != NULL && rec->solve_time != NULL) start = clock();
    status = walkopt_lmpc_step(&st->mpc, &in, &out);
    if (rec != NULL && rec->solve_time != NULL)
        rec->solve_time[k] = (double)(clock() - start) / CLOCKS_PER_SEC;
    if (status != WALKOPT_OK) {
        st->failure_sample = k;
        st->failure_status = status;
        st->failure_fallback = out.fallback;
        note_event(st, WALKOPT_EVENT_SOLVER_FAILURE, k * T, 0.0);
        return 0;
    }
    target[0] = out.footsteps[0][0];
    target[1] = out.footsteps[0][1];
    /* the reference's yaw of F_{c+1} (past its end, steps in place: the last two repeat) */
    j = c + 1 < cfg->n_reference ? c + 1 : cfg->n_reference - 2 + (c + 1 - cfg->n_reference) % 2;
    target_theta = cfg->reference[3 * j + 2];
    if (rec != NULL) {
        rec->jerks[2 * k] = out.jerk[0];
        rec->jerks[2 * k + 1] = out.jerk[1];
        rec->planned[2 * k] = target[0];
        rec->planned[2 * k + 1] = target[1];
    }
    st->n_ticks = k + 1;
    if (c + 1 < WALKOPT_N_FOOTSTEPS) {
        touchdown = walkopt_touchdown[c + 1];
        liftoff = walkopt_liftoff[c + 1];
    } else { /* stopped: no foot leaves the ground again */
        touchdown = liftoff = WALKOPT_TICKS + 1;
    }

    /* the fine grid over [kT, (k+1)T], a push inside the interval at its fine instant */
    n_fine = cfg->n_sub + (k == WALKOPT_TICKS - 1 ? 1 : 0);
    pushed_now = k == cfg->push_sample && cfg->push_index > 0;
    for (n = 0; n < n_fine; ++n) {
        const double tau = n * h, t = k * T + tau;
        double com[3][2], fraction = 0.0;
        if (pushed_now && n >= cfg->push_index) {
            double mid[3][2];
            lipm_step(&st->x[0][0], out.jerk, cfg->push_offset, &mid[0][0]);
            mid[1][0] += cfg->push_dv[0];
            mid[1][1] += cfg->push_dv[1];
            lipm_step(&mid[0][0], out.jerk, tau - cfg->push_offset, &com[0][0]);
        } else {
            lipm_step(&st->x[0][0], out.jerk, tau, &com[0][0]);
        }
        if (k >= liftoff) {
            fraction = tau / ((touchdown - k) * T);
            if (!(fraction < 1.0)) fraction = 1.0;
        }
        if (rec != NULL) {
            const int f = st->n_fine;
            rec->fine_time[f] = t;
            for (i = 0; i < 3; ++i) {
                rec->fine_com[6 * f + 2 * i] = com[i][0];
                rec->fine_com[6 * f + 2 * i + 1] = com[i][1];
            }
            rec->fine_swing[2 * f] = st->swing[0] + (target[0] - st->swing[0]) * fraction;
            rec->fine_swing[2 * f + 1] = st->swing[1] + (target[1] - st->swing[1]) * fraction;
            rec->fine_step[f] = c + 1;
        }
        ++st->n_fine;
        if (cfg->judge) {
            const double d = sole_distance(cfg, st, k, n, com);
            if (d > cfg->sole_tolerance) note_event(st, WALKOPT_EVENT_COP_OUTSIDE, t, d);
        }
    }
    if (pushed_now) {
        lipm_step(&st->x[0][0], out.jerk, cfg->push_offset, &st->x[0][0]);
        st->x[1][0] += cfg->push_dv[0];
        st->x[1][1] += cfg->push_dv[1];
        lipm_step(&st->x[0][0], out.jerk, T - cfg->push_offset, &st->x[0][0]);
    } else {
        lipm_step(&st->x[0][0], out.jerk, T, &st->x[0][0]);
    }
    record_state(rec, k + 1, st->x);
    if (k >= liftoff) { /* in the air: a 1/(samples left) share of the way to the target */
        st->swing[0] = st->swing[0] + (target[0] - st->swing[0]) / (touchdown - k);
        st->swing[1] = st->swing[1] + (target[1] - st->swing[1]) / (touchdown - k);
    }
    if (touchdown == k + 1) {
        st->feet[c + 1][0] = target[0];
        st->feet[c + 1][1] = target[1];
        st->feet[c + 1][2] = target_theta;
        st->touchdown_time[c + 1] = (k + 1) * T;
        st->n_landed = c + 2;
        st->swing[0] = st->feet[c][0]; /* the foot on F_c lifts next */
        st->swing[1] = st->feet[c][1];
    }
    st->sample = k + 1;
    for (i = 0; i < 2; ++i) {
        const int f = walkopt_support[k + 1][i];
        if (f >= 0 && f < st->n_landed) {
            const double dx = st->x[0][0] - st->feet[f][0], dy = st->x[0][1] - st->feet[f][1];
            const double d = sqrt(dx * dx + dy * dy);
            if (d < dist) dist = d;
        }
    }
    check_return(cfg, st, k + 1);
    if (dist > cfg->fall_distance) {
        st->diverged_sample = k + 1;
        note_event(st, WALKOPT_EVENT_COM_DIVERGED, (k + 1) * T, dist);
        return 0;
    }
    return 1;
}

int walkopt_loop_run(const walkopt_loop_config *cfg, walkopt_loop_state *st, int until,
                     walkopt_loop_record *rec) {
    if (st == NULL || !check_config(cfg, rec)) return WALKOPT_BAD_INPUT;
    if (until < 0 || until > WALKOPT_TICKS) return WALKOPT_BAD_INPUT;
    if (st->sample < 0 || st->sample > WALKOPT_TICKS || st->n_landed < 2 ||
        st->n_landed > WALKOPT_N_FOOTSTEPS ||
        (st->sample < WALKOPT_TICKS && st->n_landed != walkopt_known[st->sample] + 1))
        return WALKOPT_BAD_INPUT; /* not a started state */
    while (!st->finished && st->sample < until) {
        /* judged: every event of tick k is at k T or later, so one before that is the first */
        if (cfg->judge && st->event != WALKOPT_EVENT_NONE &&
            st->event_time < st->sample * WALKOPT_T) {
            st->finished = 1;
            break;
        }
        if (!tick(cfg, st, rec)) st->finished = 1;
    }
    if (st->sample >= WALKOPT_TICKS) st->finished = 1;
    return WALKOPT_OK;
}

int walkopt_loop_simulate(const walkopt_loop_config *cfg, walkopt_loop_state *st,
                          walkopt_loop_record *rec) {
    const int status = walkopt_loop_start(cfg, st, rec);
    return status != WALKOPT_OK ? status : walkopt_loop_run(cfg, st, WALKOPT_TICKS, rec);
}
