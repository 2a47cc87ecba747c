/* The plant's model layer (model.h): plant_fmu/plant.py's Plant behind the variables of
   plant_fmu/twolink_plant_slave.py's TwoLinkPlant, in C. No FMI here. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "rk_setup.c"

struct model {
    struct {                        /* the state block (model_state) */
        values v;
        double x[4];                /* q1, q1dot, q2, q2dot */
        double tau_applied[2];
        int initialized, last_step_refused;
    } state;
    double coefficients[6];         /* derived from the parameters */
    rk_method method;
    double method_step;             /* the communication step `method` was prepared for (0: none) */
};

typedef char state_has_no_padding[sizeof(((model *)0)->state) == sizeof(values) + 6 * sizeof(double)
                                  + 2 * sizeof(int) ? 1 : -1];

#define MAX_STEP 0.1  /* plant_fmu.plant.MAX_STEP: the longest communication step the plant takes, s */
#define RESTORE_FAILED "fmi2SetFMUstate failed, no state restored: "  /* DeclaredSlave._set_fmu_state's words */

size_t model_size(void) { return sizeof(model); }
values *model_values(model *m) { return &m->state.v; }

void *model_state(model *m, size_t *size)
{
    *size = sizeof m->state;
    return &m->state;
}

/* TwoLinkPlant's getters: the state, what the actuators applied, the energy, the status. */
static void write_outputs(model *m)
{
    values *v = &m->state.v;
    const double *x = m->state.x;
    v->r[R_Q_1] = x[0]; v->r[R_QD_1] = x[1]; v->r[R_Q_2] = x[2]; v->r[R_QD_2] = x[3];
    v->r[R_TAU_APPLIED_1] = m->state.tau_applied[0];
    v->r[R_TAU_APPLIED_2] = m->state.tau_applied[1];
    v->r[R_ENERGY] = m->state.initialized ? arm_energy(m->coefficients, x) : NAN;
    v->i[I_STATUS] = m->state.initialized ? m->state.last_step_refused : -1;
}

/* TwoLinkPlant._state before initialization: the start state the parameters say. */
void model_values_changed(model *m)
{
    if (m->state.initialized) return;
    values *v = &m->state.v;
    double x0[4] = {v->r[R_Q_START_1], v->r[R_QD_START_1], v->r[R_Q_START_2], v->r[R_QD_START_2]};
    memcpy(m->state.x, x0, sizeof x0);
    write_outputs(m);
}

void model_reset(model *m)
{
    start_values(&m->state.v);
    m->state.initialized = 0;
    model_values_changed(m);
}

/* Plant.__init__ from the parameters (ArmParameters, PlantSettings), without touching the state; a failure
   logged after `failed`. */
static int derive(model *m, const model_log *log, const char *failed)
{
    const values *v = &m->state.v;
    message_buffer message;
    snprintf(message.text, sizeof message.text, "%s", failed);
    if (!parameters_valid(v, &message, log)) return MODEL_ERROR;
    arm_coefficients(v->r[R_M1], v->r[R_M2], v->r[R_L1], v->r[R_L2], v->r[R_LC1], v->r[R_LC2], v->r[R_I1],
                     v->r[R_I2], v->r[R_G], m->coefficients);
    m->method_step = 0.0;
    return MODEL_OK;
}

/* DeclaredSlave.exit_initialization_mode -> TwoLinkPlant.initialize. */
int model_initialize(model *m, const model_log *log)
{
    if (derive(m, log, "initialization failed: ") != MODEL_OK) return MODEL_ERROR;
    const values *v = &m->state.v;
    double x0[4] = {v->r[R_Q_START_1], v->r[R_QD_START_1], v->r[R_Q_START_2], v->r[R_QD_START_2]};
    memcpy(m->state.x, x0, sizeof x0);
    m->state.tau_applied[0] = m->state.tau_applied[1] = 0.0;
    m->state.initialized = 1;
    m->state.last_step_refused = 0;
    write_outputs(m);
    return MODEL_OK;
}

/* TwoLinkPlant.restore_state's checks: a finite x, the torque applied within the actuators' limits when they
   saturate (the torque input any number: the step refuses a non-finite one). */
static int state_invalid(const model *m, message_buffer *out)
{
    const values *v = &m->state.v;
    char name[40];
    for (int i = 0; i < 4; i++) {
        snprintf(name, sizeof name, "x[%d]", i + 1);
        if (check_state_real(out, name, m->state.x[i], -INFINITY, INFINITY, 1)) return 1;
    }
    for (int i = 0; i < 2; i++) {
        double limit = v->b[B_SATURATE] ? v->r[R_TAU_MAX_1 + i] : INFINITY;
        snprintf(name, sizeof name, "tau_applied[%d]", i + 1);
        if (check_state_real(out, name, m->state.tau_applied[i], -limit, limit, 1)) return 1;
    }
    if (m->state.last_step_refused != 0 && m->state.last_step_refused != 1) {
        message_append(out, "last_step_refused = %d: must be true or false", m->state.last_step_refused);
        return 1;
    }
    return 0;
}

/* DeclaredSlave._restore -> TwoLinkPlant.restore_state: the values' types, the parameters, the state checked;
   the outputs follow from the state (TwoLinkPlant's getters). Else the message logged. */
int model_restored(model *m, const model_log *log)
{
    message_buffer message = {RESTORE_FAILED};
    if (m->state.initialized != 1) {
        message_append(&message, "initialized = %d: the state is not of an initialized instance",
                       m->state.initialized);
    } else if (!check_state_values(&message, &m->state.v)) {
        if (derive(m, log, RESTORE_FAILED) != MODEL_OK) return MODEL_ERROR;
        if (!state_invalid(m, &message)) {
            write_outputs(m);
            return MODEL_OK;
        }
    }
    log->write(log->context, MODEL_ERROR, message.text);
    return MODEL_ERROR;
}

static void repr_tuple(char *out, size_t size, const double *values, int n)  /* repr(tuple of floats) */
{
    size_t used = (size_t)snprintf(out, size, "(");
    for (int k = 0; k < n && used < size; k++) {
        char number[40];
        python_float_repr(values[k], number, sizeof number);
        used += (size_t)snprintf(out + used, size - used, "%s%s", k ? ", " : "", number);
    }
    if (used < size) snprintf(out + used, size - used, ")");
}

static int refuse(model *m, const model_log *log, double t, const char *reason)
{
    char text[768];
    snprintf(text, sizeof text, "t = %g s: step refused, state kept: %s", t, reason);
    log->write(log->context, MODEL_DISCARD, text);
    m->state.last_step_refused = 1;
    write_outputs(m);
    return MODEL_DISCARD;
}

/* TwoLinkPlant.step -> Plant.step: refuses a step beyond MAX_STEP, a non-finite torque and a diverged state, the
   state kept. */
int model_step(model *m, double t, double h, const model_log *log)
{
    values *v = &m->state.v;
    double tau[2] = {v->r[R_TAU_1], v->r[R_TAU_2]};
    char reason[512], number[40];
    if (h > MAX_STEP) {             /* TwoLinkPlant.step */
        python_float_repr(h, number, sizeof number);
        snprintf(reason, sizeof reason, "communication step size %s must be <= %g s", number, MAX_STEP);
        return refuse(m, log, t, reason);
    }
    for (int i = 0; i < 2; i++)
        if (!isfinite(tau[i])) {
            python_float_repr(tau[i], number, sizeof number);
            snprintf(reason, sizeof reason, "input tau[%d] = %s is not finite", i + 1, number);
            return refuse(m, log, t, reason);
        }
    int saturate = v->b[B_SATURATE];
    if (saturate)
        for (int i = 0; i < 2; i++) tau[i] = clipped(tau[i], -v->r[R_TAU_MAX_1 + i], v->r[R_TAU_MAX_1 + i]);
    if (h != m->method_step) {      /* FixedStepIntegrator._prepare */
        int substeps = v->i[I_SUBSTEPS];
        rk_prepare(&m->method, m->coefficients, tableau_named(v->s[S_INTEGRATOR]), h / substeps, substeps);
        m->method_step = h;
    }
    double x[4];
    memcpy(x, m->state.x, sizeof x);
    if (!twolink_rk_step(&m->method, tau[0], tau[1], x)) {
        char state[200], torque[100];
        repr_tuple(state, sizeof state, m->state.x, 4);
        repr_tuple(torque, sizeof torque, tau, 2);
        snprintf(reason, sizeof reason, "the arm's state diverged over the step of %g s from x = %s with the torque "
                 "%s applied%s; the state is kept", h, state, torque,
                 saturate ? "" : " (saturate is false: the torque is not limited)");
        return refuse(m, log, t, reason);
    }
    memcpy(m->state.x, x, sizeof x);
    m->state.tau_applied[0] = tau[0];
    m->state.tau_applied[1] = tau[1];
    m->state.last_step_refused = 0;
    write_outputs(m);
    return MODEL_OK;
}
