/* The controller's model layer (model.h): controller_fmu/flmpc_controller_slave.py's FLMPCController and
   what controller_fmu/core.py's FlMpcController does around the compiled step (step_native.c): the setup
   (mpc_setup.c), the delay compensation, the safe torque, the time budget, the sample instants, the fault
   log. No FMI here. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "rk_setup.c"
#include "step_native.c"
#include "mpc_setup.h"

typedef char moves_fit_step_native[MAX_MOVES == MAX_MOVES_DECLARED ? 1 : -1];

#define MAX_COST_ROWS (2 * MAX_N2)

struct model {
    struct {                        /* the state block (model_state): no padding after values (see below) */
        values v;
        double previous_moves[MAX_N];  /* step_native's controller memory: the last optimal moves, */
        double last_tau[2];
        double next_sample;         /* the next sample's index k (t = k Ts) */
        char reported[256];         /* the fault last logged ("" none) */
        int active[MAX_ROWS], n_active; /* the LDP's active set */
        int initialized;            /* the last bytes: a corrupted last byte is refused, not padding */
    } state;
    controller c;                   /* step_native.c's, pointing at the arrays below */
    double gain[MAX_N * (MAX_COST_ROWS + 4)], metric[MAX_N * MAX_N], work[MAX_N * MAX_N];
    double F[MAX_COST_ROWS * 4], H[MAX_COST_ROWS * MAX_N];
    double reference_and_state[MAX_COST_ROWS + 4];
    int preview_steps[MAX_N2];
    rk_method predictor;            /* delay compensation: the controller's arm model, one step of Ts */
    int input_reference;            /* reference = input */
};

typedef char state_has_no_padding[sizeof(((model *)0)->state) == sizeof(values) + (MAX_N + 3) * sizeof(double)
                                  + 256 + (MAX_ROWS + 2) * sizeof(int) ? 1 : -1];

#define MAX_SAMPLES 9007199254740992.0  /* flmpc_controller_slave.MAX_SAMPLES: beyond, k Ts is not exact */
#define RESTORE_FAILED "fmi2SetFMUstate failed, no state restored: "  /* DeclaredSlave._set_fmu_state's words */

size_t model_size(void) { return sizeof(model); }
values *model_values(model *m) { return &m->state.v; }
void model_values_changed(model *m) { (void)m; }

void *model_state(model *m, size_t *size)
{
    memcpy(m->state.previous_moves, m->c.previous_moves, sizeof m->state.previous_moves);
    memcpy(m->state.active, m->c.active, sizeof m->state.active);
    m->state.n_active = m->c.n_active;
    *size = sizeof m->state;
    return &m->state;
}

void model_reset(model *m)
{
    start_values(&m->state.v);
    m->state.initialized = 0;
}

static int code_of(const char *const *names, int n, const char *name)
{
    for (int k = 0; k < n; k++)
        if (strcmp(names[k], name) == 0) return k;
    return -1;
}

/* ReferenceSettings.from_parameters: with a built-in kind, a parameter the host did not set takes the kind's
   documented default, not its start value (the square's). */
static void resolve_reference(values *v)
{
    for (int k = 0; k < N_REFERENCE_DEFAULTS; k++) {
        const reference_default *d = &REFERENCE_DEFAULTS[k];
        if (!v->given[d->vr] && strcmp(d->kind, v->s[S_REFERENCE]) == 0) v->r[d->slot] = d->value;
    }
}

/* FlMpcController.__init__ (and FLMPCController.initialize's reference, its values in force written back as
   the slave does): everything derived from the parameters, the memory untouched; a failure logged after `failed`. */
static int derive(model *m, const model_log *log, const char *failed)
{
    values resolved = m->state.v;
    message_buffer message;
    snprintf(message.text, sizeof message.text, "%s", failed);
    resolve_reference(&resolved);
    if (!parameters_valid(&resolved, &message, log)) return MODEL_ERROR;
    m->state.v = resolved;
    const values *v = &m->state.v;
    controller *c = &m->c;
    int N1 = v->i[I_N1], N2 = v->i[I_N2], Nu = v->i[I_NU], outputs = N2 - N1 + 1;
    int delay = v->b[B_DELAY_COMPENSATION];
    arm_coefficients(v->r[R_ARM_M1], v->r[R_ARM_M2], v->r[R_ARM_L1], v->r[R_ARM_L2], v->r[R_ARM_LC1],
                     v->r[R_ARM_LC2], v->r[R_ARM_I1], v->r[R_ARM_I2], v->r[R_ARM_G], c->arm);
    for (int i = 0; i < 2; i++) {
        c->tau_lb[i] = v->r[R_TAU_MIN_1 + i];
        c->tau_ub[i] = v->r[R_TAU_MAX_1 + i];
        c->amplitude[i] = v->r[R_REFERENCE_AMPLITUDE_1 + i];
        c->offset[i] = v->r[R_REFERENCE_OFFSET_1 + i];
    }
    c->Ts = v->r[R_TS];
    c->moves = Nu;
    c->outputs = outputs;
    c->technique = code_of(TECHNIQUE_NAMES, N_TECHNIQUES, v->s[S_TECHNIQUE]);
    c->mapping = code_of(MAPPING_NAMES, N_MAPPINGS, v->s[S_MAPPING]);
    c->period = v->r[R_REFERENCE_PERIOD];
    m->input_reference = strcmp(v->s[S_REFERENCE], "input") == 0;
    c->reference_kind = m->input_reference ? 0 : code_of(REFERENCE_NAMES, N_REFERENCES, v->s[S_REFERENCE]);
    prediction_matrices(c->Ts, N1, N2, Nu, strcmp(v->s[S_TAIL], "hold") == 0, m->F, m->H);
    if (!mpc_gain(2 * outputs, 2 * Nu, m->F, m->H, v->r[R_LAMBDA], m->gain, m->metric, m->work)) {
        message_append(&message, "Gamma^T Gamma = H^T H + lambda I is not positive definite to working precision");
        log->write(log->context, MODEL_ERROR, message.text);
        return MODEL_ERROR;
    }
    c->gain = m->gain;
    c->metric = m->metric;
    c->reference_and_state = m->reference_and_state;
    for (int i = 0; i < outputs; i++)  /* the preview rows of the cost; with delay compensation one row later */
        m->preview_steps[i] = (delay ? (N1 + i < N2 - 1 ? N1 + i : N2 - 1) : N1 - 1 + i) + 1;
    c->preview_steps = m->preview_steps;
    rk_prepare(&m->predictor, c->arm, tableau_named(PREDICTOR_INTEGRATOR), c->Ts / PREDICTOR_SUBSTEPS,
               PREDICTOR_SUBSTEPS);
    return MODEL_OK;
}

/* FLMPCController.initialize: a new controller (FlMpcController.reset), the first sample next. */
int model_initialize(model *m, const model_log *log)
{
    if (derive(m, log, "initialization failed: ") != MODEL_OK) return MODEL_ERROR;
    memset(m->c.previous_moves, 0, sizeof m->c.previous_moves);
    m->c.n_active = 0;
    m->state.last_tau[0] = m->state.last_tau[1] = 0.0;
    m->state.next_sample = 0.0;
    m->state.reported[0] = '\0';
    m->state.initialized = 1;
    m->state.v.i[I_STATUS] = 0;
    return MODEL_OK;
}

/* FLMPCController._checked_outputs and restore_state's checks of the outputs, next_sample and the fault text. */
static int outputs_invalid(const model *m, message_buffer *out)
{
    const values *v = &m->state.v;
    char name[40];
    for (int i = 0; i < 2; i++) {
        snprintf(name, sizeof name, "tau[%d]", i + 1);
        if (check_state_real(out, name, v->r[R_TAU_1 + i], m->c.tau_lb[i], m->c.tau_ub[i], 1)) return 1;
        snprintf(name, sizeof name, "tau_mpc[%d]", i + 1);
        if (check_state_real(out, name, v->r[R_TAU_MPC_1 + i], -INFINITY, INFINITY, 1)) return 1;
        snprintf(name, sizeof name, "v[%d]", i + 1);
        if (check_state_real(out, name, v->r[R_V_1 + i], -INFINITY, INFINITY, 1)) return 1;
        snprintf(name, sizeof name, "v_lb[%d]", i + 1);
        if (check_state_real(out, name, v->r[R_V_LB_1 + i], -INFINITY, INFINITY, 0)) return 1;
        snprintf(name, sizeof name, "v_ub[%d]", i + 1);
        if (check_state_real(out, name, v->r[R_V_UB_1 + i], -INFINITY, INFINITY, 0)) return 1;
    }
    int status = v->i[I_STATUS], n_dropped = v->i[I_N_DROPPED];
    if (check_state_integer(out, "status", status, OK_STATUS, OVERTIME_STATUS)
        || check_state_integer(out, "n_dropped", n_dropped, 0, m->c.moves - 1))
        return 1;
    if ((n_dropped > 0) != (status == RELAXED_STATUS)) {
        message_append(out, "n_dropped = %d with status %d: moves are dropped exactly when the status is %d",
                       n_dropped, status, RELAXED_STATUS);
        return 1;
    }
    if (check_state_real(out, "step_time_us", v->r[R_STEP_TIME_US], 0.0, INFINITY, 1)
        || check_state_count(out, "next_sample", m->state.next_sample, 0.0, MAX_SAMPLES)
        || check_state_text(out, "reported", m->state.reported, sizeof m->state.reported))
        return 1;
    if ((m->state.reported[0] != '\0') != (status >= FALLBACK_STATUS)) {
        char text[100];
        python_str_repr(m->state.reported, text, sizeof text);
        message_append(out, "reported = %s with status %d: a fault is reported exactly when the status is %d or "
                       "more", text, status, FALLBACK_STATUS);
        return 1;
    }
    return 0;
}

/* FlMpcController.restore's checks of its memory: Nu finite moves (the unused rest zero), a last torque within
   the limits, the LDP's active set (qp.LdpSolver.restore: distinct rows of S). */
static int memory_invalid(const model *m, message_buffer *out)
{
    int moves = m->c.moves, rows = 4 * moves, n = m->state.n_active, seen[MAX_ROWS] = {0};
    char name[40];
    for (int k = 0; k < MAX_N; k++) {
        double move = m->state.previous_moves[k];
        snprintf(name, sizeof name, "previous_moves[%d][%d]", k / 2 + 1, k % 2 + 1);
        if (k < 2 * moves ? check_state_real(out, name, move, -INFINITY, INFINITY, 1)
                          : check_state_real(out, name, move, 0.0, 0.0, 1))  /* beyond Nu: 0 as reset */
            return 1;
    }
    for (int i = 0; i < 2; i++) {
        snprintf(name, sizeof name, "last_tau[%d]", i + 1);
        if (check_state_real(out, name, m->state.last_tau[i], m->c.tau_lb[i], m->c.tau_ub[i], 1)) return 1;
    }
    if (check_state_integer(out, "the active set's size", n, 0, rows)) return 1;
    for (int k = 0; k < n; k++) {
        int row = m->state.active[k];
        if (check_state_integer(out, "active set row", row, 0, rows - 1)) return 1;
        if (seen[row]) {
            message_append(out, "active set row %d twice: must be distinct rows of S", row);
            return 1;
        }
        seen[row] = 1;
    }
    return 0;
}

/* DeclaredSlave._restore -> FLMPCController.restore_state -> FlMpcController.restore: every field checked (the
   values' types, the parameters, the outputs, the memory) before the memory is taken; else the message logged. */
int model_restored(model *m, const model_log *log)
{
    message_buffer message = {RESTORE_FAILED};
    if (m->state.initialized != 1) {
        message_append(&message, "initialized = %d: the state is not of an initialized instance",
                       m->state.initialized);
    } else if (!check_state_values(&message, &m->state.v)) {
        if (derive(m, log, RESTORE_FAILED) != MODEL_OK) return MODEL_ERROR;
        if (!outputs_invalid(m, &message) && !memory_invalid(m, &message)) {
            memcpy(m->c.previous_moves, m->state.previous_moves, sizeof m->c.previous_moves);
            memcpy(m->c.active, m->state.active, sizeof m->c.active);
            m->c.n_active = m->state.n_active;
            return MODEL_OK;
        }
    }
    log->write(log->context, MODEL_ERROR, message.text);
    return MODEL_ERROR;
}

double monotonic_us(void);  /* clock.c */

typedef struct {
    double tau[2], tau_mpc[2], v[2], v_lb[2], v_ub[2];
    int status, n_dropped;
    char reason[160];
} control_output;

static int all_finite(const double *x, int n)
{
    for (int k = 0; k < n; k++)
        if (!isfinite(x[k])) return 0;
    return 1;
}

/* FlMpcController._safe_output: clip(alpha(x)) for a finite x, else the last torque sent; the moves forgotten. */
static void safe_output(model *m, const double *x, int status, const char *reason, control_output *out)
{
    const controller *c = &m->c;
    double tau[2] = {m->state.last_tau[0], m->state.last_tau[1]};
    memset(m->c.previous_moves, 0, sizeof m->c.previous_moves);
    if (all_finite(x, 4)) {
        double beta[2][2], alpha[2];
        arm_linearizing_terms(c->arm, x, beta, alpha);
        if (all_finite(alpha, 2))
            for (int i = 0; i < 2; i++) tau[i] = clipped(alpha[i], c->tau_lb[i], c->tau_ub[i]);
    }
    for (int i = 0; i < 2; i++) {
        m->state.last_tau[i] = tau[i];
        out->tau[i] = clipped(tau[i], c->tau_lb[i], c->tau_ub[i]);
        out->tau_mpc[i] = tau[i];
        out->v[i] = 0.0;
        out->v_lb[i] = -INFINITY;
        out->v_ub[i] = INFINITY;
    }
    out->status = status;
    out->n_dropped = 0;
    snprintf(out->reason, sizeof out->reason, "%s", reason);
}

/* FlMpcController._step: the state (predicted one step ahead with delay compensation), the compiled step, the
   time budget; the safe torque where any fails. The cost's reference rows are in place. */
static void control_step(model *m, const double *measured, double start_us, control_output *out)
{
    double x[4], result[OUTPUTS_OF_STEP];
    memcpy(x, measured, sizeof x);
    if (!all_finite(x, 4)) {
        safe_output(m, x, FAILURE_STATUS[1], FAILURE_REASON[1], out);
        return;
    }
    if (m->state.v.b[B_DELAY_COMPENSATION]) {  /* _predict_one_step: Plant(arm, saturate=False).step(last_tau, Ts) */
        double predicted[4];
        memcpy(predicted, x, sizeof predicted);
        if (!twolink_rk_step(&m->predictor, m->state.last_tau[0], m->state.last_tau[1], predicted)) {
            safe_output(m, x, PREDICTION_DIVERGED_STATUS, PREDICTION_DIVERGED_REASON, out);
            return;
        }
        memcpy(x, predicted, sizeof x);
    }
    int n_dropped = twolink_controller_step(&m->c, x, result);
    if (n_dropped < 0) {
        safe_output(m, x, FAILURE_STATUS[-n_dropped], FAILURE_REASON[-n_dropped], out);
        return;
    }
    double budget = m->state.v.r[R_MAX_STEP_TIME_US];
    if (budget != 0.0 && monotonic_us() - start_us > budget) {
        char reason[120];
        snprintf(reason, sizeof reason, "the step took longer than max_step_time_us = %g", budget);
        safe_output(m, x, OVERTIME_STATUS, reason, out);
        return;
    }
    for (int i = 0; i < 2; i++) {
        out->tau[i] = result[i];
        out->tau_mpc[i] = result[2 + i];
        out->v[i] = result[4 + i];
        out->v_lb[i] = result[6 + i];
        out->v_ub[i] = result[8 + i];
        m->state.last_tau[i] = result[i];
    }
    out->status = n_dropped ? RELAXED_STATUS : OK_STATUS;
    out->n_dropped = n_dropped;
    out->reason[0] = '\0';
}

/* FLMPCController._report: a fault (status >= FALLBACK) logged once when it starts or changes, and its end once. */
static void report(model *m, double t, const control_output *out, const model_log *log)
{
    const char *reason = out->status >= FALLBACK_STATUS ? out->reason : "";
    char text[600];
    if (strcmp(reason, m->state.reported) == 0) return;
    if (reason[0]) {
        snprintf(text, sizeof text, "t = %g s: safe torque sent (status %d): %s", t, out->status, reason);
        log->write(log->context, MODEL_WARNING, text);
    } else {
        snprintf(text, sizeof text, "t = %g s: recovered (status %d) after: %s", t, out->status, m->state.reported);
        log->write(log->context, MODEL_OK, text);
    }
    snprintf(m->state.reported, sizeof m->state.reported, "%s", reason);
}

/* FLMPCController._sample: sample k's inputs (or the built-in reference's preview of (k + j) Ts) -> the step ->
   the outputs. */
static void sample(model *m, long long k, const model_log *log)
{
    values *v = &m->state.v;
    double x[4] = {v->r[R_Q_1], v->r[R_QD_1], v->r[R_Q_2], v->r[R_QD_2]}, r_now[2];
    double start = monotonic_us();
    if (m->input_reference) {   /* r(k) held over the horizon */
        r_now[0] = v->r[R_R_1];
        r_now[1] = v->r[R_R_2];
        for (int i = 0; i < m->c.outputs; i++) {
            m->reference_and_state[2 * i] = r_now[0];
            m->reference_and_state[2 * i + 1] = r_now[1];
        }
    } else {
        twolink_reference(&m->c, k, r_now);
    }
    control_output out;
    control_step(m, x, start, &out);
    double elapsed = monotonic_us() - start;
    for (int i = 0; i < 2; i++) {
        v->r[R_TAU_1 + i] = out.tau[i];
        v->r[R_TAU_MPC_1 + i] = out.tau_mpc[i];
        v->r[R_V_1 + i] = out.v[i];
        v->r[R_V_LB_1 + i] = out.v_lb[i];
        v->r[R_V_UB_1 + i] = out.v_ub[i];
        v->r[R_R_USED_1 + i] = r_now[i];
    }
    v->i[I_STATUS] = out.status;
    v->i[I_N_DROPPED] = out.n_dropped;
    v->r[R_STEP_TIME_US] = elapsed;
    report(m, (double)k * m->c.Ts, &out, log);
}

/* core.step_divides: the communication step divides Ts (to round-off). */
static int step_divides(double step, double Ts)
{
    if (!(step > 0)) return 0;
    double ratio = Ts / step, nearest = nearbyint(ratio);
    return nearest >= 1 && fabs(ratio - nearest) < 1e-9 * ratio;
}

#define SAMPLE_TOLERANCE 0.01       /* core.SAMPLE_TOLERANCE: of the communication step */
#define MAX_SAMPLES 9007199254740992.0  /* core.MAX_SAMPLES = 2^53 */

enum { HOLD, SAMPLE, NO_SAMPLE_INSTANT };

/* core.sample_instant: SAMPLE with *k the sample the step [t, t + h] starts (|t - k Ts| <= SAMPLE_TOLERANCE h),
   HOLD, or NO_SAMPLE_INSTANT with the reason in why (the step strides over a sample instant, or t is not
   finite or beyond MAX_SAMPLES Ts). */
static int sample_instant(double t, double h, double Ts, double next_sample, double *k, char *why, size_t size)
{
    char time[40], end[40], instant[40];
    python_float_repr(t, time, sizeof time);
    if (!(fabs(t) <= MAX_SAMPLES * Ts)) {
        snprintf(why, size, "time %s s: must be finite and within %.0f Ts", time, MAX_SAMPLES);
        return NO_SAMPLE_INSTANT;
    }
    double nearest = nearbyint(t / Ts), tolerance = SAMPLE_TOLERANCE * h;
    if (fabs(t - nearest * Ts) <= tolerance) {
        *k = nearest;
        return nearest >= next_sample ? SAMPLE : HOLD;
    }
    double after = floor(t / Ts) + 1;
    if (t + h > after * Ts + tolerance) {
        python_float_repr(t + h, end, sizeof end);
        python_float_repr(after * Ts, instant, sizeof instant);
        snprintf(why, size, "time %s s stands for no sample instant: the step to %s s strides over %.0f Ts = %s s, "
                 "and a sample is taken where a step starts, at a time within %g h of k Ts", time, end, after,
                 instant, SAMPLE_TOLERANCE);
        return NO_SAMPLE_INSTANT;
    }
    return HOLD;
}

/* FLMPCController.step: a sample at each instant k Ts (its time k Ts, never the host's t), the outputs held
   between; a step refused (MODEL_DISCARD, logged as such, the state kept) if h does not divide Ts or the step
   stands for no sample instant. */
int model_step(model *m, double t, double h, const model_log *log)
{
    double Ts = m->c.Ts, k = 0.0;
    char text[400], why[300];
    int found = NO_SAMPLE_INSTANT;
    if (step_divides(h, Ts))
        found = sample_instant(t, h, Ts, m->state.next_sample, &k, why, sizeof why);
    else
        snprintf(why, sizeof why, "communication step %g s does not divide the sampling time Ts = %g s", h, Ts);
    if (found == NO_SAMPLE_INSTANT) {
        snprintf(text, sizeof text, "t = %g s: step refused, state kept: %s", t, why);
        log->write(log->context, MODEL_DISCARD, text);
        return MODEL_DISCARD;
    }
    if (found == SAMPLE) {
        sample(m, (long long)k, log);
        m->state.next_sample = k + 1;
    }
    return MODEL_OK;
}
