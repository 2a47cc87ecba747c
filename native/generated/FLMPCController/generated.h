/* Generated for FLMPCController.fmu by orchestrator/standalone/build.py from the declarations: do not edit.
   After a change of the declarations: python -m orchestrator.standalone.build --write-headers */
#ifndef GENERATED_H
#define GENERATED_H

#include <math.h>

#define MODEL_IDENTIFIER "FLMPCController"
/* The GUID: FMI 2.0's guid, or with FMI_VERSION 3 the FMI 3.0 instantiationToken */
#if defined(FMI_VERSION) && FMI_VERSION == 3
#define MODEL_GUID "{67fed875-923a-4c00-be7b-59140c5024ec}"
#else
#define MODEL_GUID "{7ecc7142-66e6-4383-ae60-cf9c2388763f}"
#endif
#define STRING_SIZE 256
#define MAX_N2 500
#define N_VARIABLES 52

enum { R_TS, R_LAMBDA, R_TAU_MIN_1, R_TAU_MIN_2, R_TAU_MAX_1, R_TAU_MAX_2, R_ARM_M1, R_ARM_M2, R_ARM_L1, R_ARM_L2, R_ARM_LC1, R_ARM_LC2, R_ARM_I1, R_ARM_I2, R_ARM_G, R_MAX_STEP_TIME_US, R_REFERENCE_AMPLITUDE_1, R_REFERENCE_AMPLITUDE_2, R_REFERENCE_PERIOD, R_REFERENCE_OFFSET_1, R_REFERENCE_OFFSET_2, R_Q_1, R_Q_2, R_QD_1, R_QD_2, R_R_1, R_R_2, R_TAU_1, R_TAU_2, R_TAU_MPC_1, R_TAU_MPC_2, R_V_1, R_V_2, R_V_LB_1, R_V_LB_2, R_V_UB_1, R_V_UB_2, R_R_USED_1, R_R_USED_2, R_STEP_TIME_US, N_REALS };
enum { I_N1, I_N2, I_NU, I_STATUS, I_N_DROPPED, N_INTEGERS };
enum { B_DELAY_COMPENSATION, N_BOOLEANS };
enum { S_TECHNIQUE, S_MAPPING, S_SOLVER, S_BACKEND, S_TAIL, S_REFERENCE, N_STRINGS };

typedef struct {
    double r[N_REALS + 1];          /* + 1: no array is empty */
    int i[N_INTEGERS + 1];
    int b[N_BOOLEANS + 1];
    char s[N_STRINGS + 1][STRING_SIZE];
    unsigned char given[N_VARIABLES];  /* by value reference: set by the host or the configuration */
} values;

static const variable_info VARIABLES[N_VARIABLES] = {
    {"Ts", TYPE_REAL, R_TS, CAUSALITY_PARAMETER},  /* vr 0 */
    {"N1", TYPE_INTEGER, I_N1, CAUSALITY_PARAMETER},  /* vr 1 */
    {"N2", TYPE_INTEGER, I_N2, CAUSALITY_PARAMETER},  /* vr 2 */
    {"Nu", TYPE_INTEGER, I_NU, CAUSALITY_PARAMETER},  /* vr 3 */
    {"lambda", TYPE_REAL, R_LAMBDA, CAUSALITY_PARAMETER},  /* vr 4 */
    {"tau_min[1]", TYPE_REAL, R_TAU_MIN_1, CAUSALITY_PARAMETER},  /* vr 5 */
    {"tau_min[2]", TYPE_REAL, R_TAU_MIN_2, CAUSALITY_PARAMETER},  /* vr 6 */
    {"tau_max[1]", TYPE_REAL, R_TAU_MAX_1, CAUSALITY_PARAMETER},  /* vr 7 */
    {"tau_max[2]", TYPE_REAL, R_TAU_MAX_2, CAUSALITY_PARAMETER},  /* vr 8 */
    {"technique", TYPE_STRING, S_TECHNIQUE, CAUSALITY_PARAMETER},  /* vr 9 */
    {"mapping", TYPE_STRING, S_MAPPING, CAUSALITY_PARAMETER},  /* vr 10 */
    {"solver", TYPE_STRING, S_SOLVER, CAUSALITY_PARAMETER},  /* vr 11 */
    {"backend", TYPE_STRING, S_BACKEND, CAUSALITY_PARAMETER},  /* vr 12 */
    {"tail", TYPE_STRING, S_TAIL, CAUSALITY_PARAMETER},  /* vr 13 */
    {"arm.m1", TYPE_REAL, R_ARM_M1, CAUSALITY_PARAMETER},  /* vr 14 */
    {"arm.m2", TYPE_REAL, R_ARM_M2, CAUSALITY_PARAMETER},  /* vr 15 */
    {"arm.l1", TYPE_REAL, R_ARM_L1, CAUSALITY_PARAMETER},  /* vr 16 */
    {"arm.l2", TYPE_REAL, R_ARM_L2, CAUSALITY_PARAMETER},  /* vr 17 */
    {"arm.lc1", TYPE_REAL, R_ARM_LC1, CAUSALITY_PARAMETER},  /* vr 18 */
    {"arm.lc2", TYPE_REAL, R_ARM_LC2, CAUSALITY_PARAMETER},  /* vr 19 */
    {"arm.I1", TYPE_REAL, R_ARM_I1, CAUSALITY_PARAMETER},  /* vr 20 */
    {"arm.I2", TYPE_REAL, R_ARM_I2, CAUSALITY_PARAMETER},  /* vr 21 */
    {"arm.g", TYPE_REAL, R_ARM_G, CAUSALITY_PARAMETER},  /* vr 22 */
    {"delay_compensation", TYPE_BOOLEAN, B_DELAY_COMPENSATION, CAUSALITY_PARAMETER},  /* vr 23 */
    {"max_step_time_us", TYPE_REAL, R_MAX_STEP_TIME_US, CAUSALITY_PARAMETER},  /* vr 24 */
    {"reference", TYPE_STRING, S_REFERENCE, CAUSALITY_PARAMETER},  /* vr 25 */
    {"reference_amplitude[1]", TYPE_REAL, R_REFERENCE_AMPLITUDE_1, CAUSALITY_PARAMETER},  /* vr 26 */
    {"reference_amplitude[2]", TYPE_REAL, R_REFERENCE_AMPLITUDE_2, CAUSALITY_PARAMETER},  /* vr 27 */
    {"reference_period", TYPE_REAL, R_REFERENCE_PERIOD, CAUSALITY_PARAMETER},  /* vr 28 */
    {"reference_offset[1]", TYPE_REAL, R_REFERENCE_OFFSET_1, CAUSALITY_PARAMETER},  /* vr 29 */
    {"reference_offset[2]", TYPE_REAL, R_REFERENCE_OFFSET_2, CAUSALITY_PARAMETER},  /* vr 30 */
    {"q[1]", TYPE_REAL, R_Q_1, CAUSALITY_INPUT},  /* vr 31 */
    {"q[2]", TYPE_REAL, R_Q_2, CAUSALITY_INPUT},  /* vr 32 */
    {"qd[1]", TYPE_REAL, R_QD_1, CAUSALITY_INPUT},  /* vr 33 */
    {"qd[2]", TYPE_REAL, R_QD_2, CAUSALITY_INPUT},  /* vr 34 */
    {"r[1]", TYPE_REAL, R_R_1, CAUSALITY_INPUT},  /* vr 35 */
    {"r[2]", TYPE_REAL, R_R_2, CAUSALITY_INPUT},  /* vr 36 */
    {"tau[1]", TYPE_REAL, R_TAU_1, CAUSALITY_OUTPUT},  /* vr 37 */
    {"tau[2]", TYPE_REAL, R_TAU_2, CAUSALITY_OUTPUT},  /* vr 38 */
    {"tau_mpc[1]", TYPE_REAL, R_TAU_MPC_1, CAUSALITY_OUTPUT},  /* vr 39 */
    {"tau_mpc[2]", TYPE_REAL, R_TAU_MPC_2, CAUSALITY_OUTPUT},  /* vr 40 */
    {"v[1]", TYPE_REAL, R_V_1, CAUSALITY_OUTPUT},  /* vr 41 */
    {"v[2]", TYPE_REAL, R_V_2, CAUSALITY_OUTPUT},  /* vr 42 */
    {"v_lb[1]", TYPE_REAL, R_V_LB_1, CAUSALITY_OUTPUT},  /* vr 43 */
    {"v_lb[2]", TYPE_REAL, R_V_LB_2, CAUSALITY_OUTPUT},  /* vr 44 */
    {"v_ub[1]", TYPE_REAL, R_V_UB_1, CAUSALITY_OUTPUT},  /* vr 45 */
    {"v_ub[2]", TYPE_REAL, R_V_UB_2, CAUSALITY_OUTPUT},  /* vr 46 */
    {"r_used[1]", TYPE_REAL, R_R_USED_1, CAUSALITY_OUTPUT},  /* vr 47 */
    {"r_used[2]", TYPE_REAL, R_R_USED_2, CAUSALITY_OUTPUT},  /* vr 48 */
    {"status", TYPE_INTEGER, I_STATUS, CAUSALITY_OUTPUT},  /* vr 49 */
    {"n_dropped", TYPE_INTEGER, I_N_DROPPED, CAUSALITY_OUTPUT},  /* vr 50 */
    {"step_time_us", TYPE_REAL, R_STEP_TIME_US, CAUSALITY_OUTPUT},  /* vr 51 */
};

static inline void start_values(values *v)
{
    v->r[R_TS] = 0.01;
    v->i[I_N1] = 2;
    v->i[I_N2] = 20;
    v->i[I_NU] = 2;
    v->r[R_LAMBDA] = 0.0001;
    v->r[R_TAU_MIN_1] = -200.0;
    v->r[R_TAU_MIN_2] = -100.0;
    v->r[R_TAU_MAX_1] = 200.0;
    v->r[R_TAU_MAX_2] = 100.0;
    copy_string(v->s[S_TECHNIQUE], "variable");
    copy_string(v->s[S_MAPPING], "exact");
    copy_string(v->s[S_SOLVER], "ldp");
    copy_string(v->s[S_BACKEND], "");
    copy_string(v->s[S_TAIL], "zero");
    v->r[R_ARM_M1] = 10.0;
    v->r[R_ARM_M2] = 5.0;
    v->r[R_ARM_L1] = 1.0;
    v->r[R_ARM_L2] = 1.0;
    v->r[R_ARM_LC1] = 0.5;
    v->r[R_ARM_LC2] = 0.5;
    v->r[R_ARM_I1] = 0.833;
    v->r[R_ARM_I2] = 0.417;
    v->r[R_ARM_G] = 9.8;
    v->b[B_DELAY_COMPENSATION] = 0;
    v->r[R_MAX_STEP_TIME_US] = 0.0;
    copy_string(v->s[S_REFERENCE], "input");
    v->r[R_REFERENCE_AMPLITUDE_1] = 0.5;
    v->r[R_REFERENCE_AMPLITUDE_2] = 1.0;
    v->r[R_REFERENCE_PERIOD] = 4.0;
    v->r[R_REFERENCE_OFFSET_1] = 0.0;
    v->r[R_REFERENCE_OFFSET_2] = 0.0;
    v->r[R_Q_1] = 0.0;
    v->r[R_Q_2] = 0.0;
    v->r[R_QD_1] = 0.0;
    v->r[R_QD_2] = 0.0;
    v->r[R_R_1] = 0.0;
    v->r[R_R_2] = 0.0;
    v->r[R_TAU_1] = 0.0;
    v->r[R_TAU_2] = 0.0;
    v->r[R_TAU_MPC_1] = 0.0;
    v->r[R_TAU_MPC_2] = 0.0;
    v->r[R_V_1] = 0.0;
    v->r[R_V_2] = 0.0;
    v->r[R_V_LB_1] = 0.0;
    v->r[R_V_LB_2] = 0.0;
    v->r[R_V_UB_1] = 0.0;
    v->r[R_V_UB_2] = 0.0;
    v->r[R_R_USED_1] = 0.0;
    v->r[R_R_USED_2] = 0.0;
    v->i[I_STATUS] = -1;
    v->i[I_N_DROPPED] = 0;
    v->r[R_STEP_TIME_US] = 0.0;
}

/* The parameters' checks, in the order the Python construction runs them: 1 and the message
   in out at the first that fails. */
static inline int check_parameters(const values *v, message_buffer *out)
{
    return check_real(out, "m1", v->r[R_ARM_M1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "m2", v->r[R_ARM_M2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "l1", v->r[R_ARM_L1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "l2", v->r[R_ARM_L2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "lc1", v->r[R_ARM_LC1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "lc2", v->r[R_ARM_LC2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "I1", v->r[R_ARM_I1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "I2", v->r[R_ARM_I2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "g", v->r[R_ARM_G], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_arm_lengths(out, v->r[R_ARM_LC1], v->r[R_ARM_L1], v->r[R_ARM_LC2], v->r[R_ARM_L2])
        || check_real(out, "Ts", v->r[R_TS], 1, 0.0001, 0, 1, 1.0, ">= 0.0001 and <= 1")
        || check_integer(out, "N1", v->i[I_N1], 1, 1, 0, 1, 500, ">= 1 and <= 500")
        || check_integer(out, "N2", v->i[I_N2], 1, 1, 0, 1, 500, ">= 1 and <= 500")
        || check_integer(out, "Nu", v->i[I_NU], 1, 1, 0, 1, 16, ">= 1 and <= 16")
        || check_real(out, "lambda", v->r[R_LAMBDA], 1, 0.0, 0, 1, 1000000.0, ">= 0 and <= 1e+06")
        || check_real(out, "tau_min[1]", v->r[R_TAU_MIN_1], 1, -1000000.0, 0, 1, 1000000.0, ">= -1e+06 and <= 1e+06")
        || check_real(out, "tau_min[2]", v->r[R_TAU_MIN_2], 1, -1000000.0, 0, 1, 1000000.0, ">= -1e+06 and <= 1e+06")
        || check_real(out, "tau_max[1]", v->r[R_TAU_MAX_1], 1, -1000000.0, 0, 1, 1000000.0, ">= -1e+06 and <= 1e+06")
        || check_real(out, "tau_max[2]", v->r[R_TAU_MAX_2], 1, -1000000.0, 0, 1, 1000000.0, ">= -1e+06 and <= 1e+06")
        || check_string(out, "technique", v->s[S_TECHNIQUE], (const char *const[]){"unconstrained", "tech1", "tech2", "variable", NULL}, "one of unconstrained, tech1, tech2, variable")
        || check_string(out, "mapping", v->s[S_MAPPING], (const char *const[]){"box", "decoupled", "exact", NULL}, "one of box, decoupled, exact")
        || check_string(out, "solver", v->s[S_SOLVER], (const char *const[]){"ldp", NULL}, "one of ldp")
        || check_string(out, "backend", v->s[S_BACKEND], NULL, "")
        || check_string(out, "tail", v->s[S_TAIL], (const char *const[]){"zero", "hold", NULL}, "one of zero, hold")
        || check_real(out, "max_step_time_us", v->r[R_MAX_STEP_TIME_US], 1, 0.0, 0, 1, 10000000.0, ">= 0 and <= 1e+07")
        || check_controller_horizons(out, v->i[I_N1], v->i[I_N2], v->i[I_NU], v->r[R_LAMBDA], v->r[R_TAU_MIN_1], v->r[R_TAU_MIN_2], v->r[R_TAU_MAX_1], v->r[R_TAU_MAX_2], v->s[S_BACKEND])
        || check_string(out, "reference", v->s[S_REFERENCE], (const char *const[]){"input", "step", "square", "sine", NULL}, "one of input, step, square, sine")
        || check_real(out, "reference_amplitude[1]", v->r[R_REFERENCE_AMPLITUDE_1], 1, -6.283185307179586, 0, 1, 6.283185307179586, ">= -6.28319 and <= 6.28319")
        || check_real(out, "reference_amplitude[2]", v->r[R_REFERENCE_AMPLITUDE_2], 1, -6.283185307179586, 0, 1, 6.283185307179586, ">= -6.28319 and <= 6.28319")
        || check_real(out, "reference_period", v->r[R_REFERENCE_PERIOD], 1, 0.001, 0, 1, 1000000.0, ">= 0.001 and <= 1e+06")
        || check_real(out, "reference_offset[1]", v->r[R_REFERENCE_OFFSET_1], 1, -6.283185307179586, 0, 1, 6.283185307179586, ">= -6.28319 and <= 6.28319")
        || check_real(out, "reference_offset[2]", v->r[R_REFERENCE_OFFSET_2], 1, -6.283185307179586, 0, 1, 6.283185307179586, ">= -6.28319 and <= 6.28319");
}

static const rk_tableau TABLEAU_RK4 = {4, {0, 0, 1, 2, 3},
    {0, 1, 2},
    {0.5, 0.5, 1.0},
    4, {0, 1, 2, 3},
    {0.16666666666666666, 0.3333333333333333, 0.3333333333333333, 0.16666666666666666}};

static const rk_tableau TABLEAU_RK8 = {12, {0, 0, 1, 3, 5, 8, 11, 15, 20, 26, 33, 41, 50},
    {0, 0, 1, 0, 2, 0, 2, 3, 0, 3, 4, 0, 3, 4, 5, 0, 3, 4, 5, 6, 0, 3, 4, 5, 6, 7, 0, 3, 4, 5, 6, 7, 8, 0, 3, 4, 5, 6, 7, 8, 9, 0, 3, 4, 5, 6, 7, 8, 9, 10},
    {0.05260015195876773, 0.0197250569845379, 0.0591751709536137, 0.02958758547680685, 0.08876275643042054, 0.2413651341592667, -0.8845494793282861, 0.924834003261792, 0.037037037037037035, 0.17082860872947386, 0.12546768756682242, 0.037109375, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.03709200011850479, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402, 0.008273789163814023, 0.6241109587160757, -3.3608926294469414, -0.868219346841726, 27.59209969944671, 20.154067550477894, -43.48988418106996, 0.47766253643826434, -2.4881146199716677, -0.590290826836843, 21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627, -0.9371424300859873, 5.186372428844064, 1.0914373489967295, -8.149787010746927, -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 2.273310147516538, -10.53449546673725, -2.0008720582248625, -17.9589318631188, 27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636},
    8, {0, 5, 6, 7, 8, 9, 10, 11},
    {0.054293734116568765, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259}};

static const char *const TECHNIQUE_NAMES[] = {"unconstrained", "tech1", "tech2", "variable"};
#define N_TECHNIQUES 4
static const char *const MAPPING_NAMES[] = {"box", "decoupled", "exact"};
#define N_MAPPINGS 3
static const char *const REFERENCE_NAMES[] = {"step", "square", "sine"};
#define N_REFERENCES 3
/* core.COMPILED_FAILURES: index -code (0 unused) */
static const int FAILURE_STATUS[] = {0, 3, 3, 2, 2, 2, 2, 2};
static const char *const FAILURE_REASON[] = {"", "non-finite state", "non-finite reference", "the state or reference is beyond 1e+150", "the mapped torque limits overflowed", "the QP solver failed (status error)", "the QP solver returned a non-finite move", "the QP is infeasible even with only the first move constrained"};
#define PREDICTION_DIVERGED_STATUS 2
#define PREDICTION_DIVERGED_REASON "the one-step prediction diverged"
#define OK_STATUS 0
#define RELAXED_STATUS 1
#define FALLBACK_STATUS 2
#define BAD_INPUT_STATUS 3
#define OVERTIME_STATUS 4
#define OUTPUTS_OF_STEP 11
#define MAX_MOVES_DECLARED 16
#define PREDICTOR_INTEGRATOR "rk8"
#define PREDICTOR_SUBSTEPS 1

/* ReferenceSettings.from_parameters: a built-in kind's value for each parameter not given */
typedef struct { const char *kind; int vr, slot; double value; } reference_default;
static const reference_default REFERENCE_DEFAULTS[] = {
    {"step", 26, R_REFERENCE_AMPLITUDE_1, 0.5},
    {"step", 27, R_REFERENCE_AMPLITUDE_2, 1.0},
    {"step", 28, R_REFERENCE_PERIOD, 4.0},
    {"step", 29, R_REFERENCE_OFFSET_1, 0.0},
    {"step", 30, R_REFERENCE_OFFSET_2, 0.0},
    {"square", 26, R_REFERENCE_AMPLITUDE_1, 0.5},
    {"square", 27, R_REFERENCE_AMPLITUDE_2, 1.0},
    {"square", 28, R_REFERENCE_PERIOD, 4.0},
    {"square", 29, R_REFERENCE_OFFSET_1, 0.0},
    {"square", 30, R_REFERENCE_OFFSET_2, 0.0},
    {"sine", 26, R_REFERENCE_AMPLITUDE_1, 0.4},
    {"sine", 27, R_REFERENCE_AMPLITUDE_2, 1.25},
    {"sine", 28, R_REFERENCE_PERIOD, 1.1},
    {"sine", 29, R_REFERENCE_OFFSET_1, 0.0},
    {"sine", 30, R_REFERENCE_OFFSET_2, 0.0},
};
#define N_REFERENCE_DEFAULTS 15

static const char *const TABLEAU_NAMES[] = {"rk4", "rk8"};
static const rk_tableau *const TABLEAUS[] = {&TABLEAU_RK4, &TABLEAU_RK8};
#define N_TABLEAUS 2

#endif
