/* Generated for TwoLinkPlant.fmu by orchestrator/standalone/build.py from the declarations: do not edit.
   After a change of the declarations: python -m orchestrator.standalone.build --write-headers */
#ifndef GENERATED_H
#define GENERATED_H

#include <math.h>

#define MODEL_IDENTIFIER "TwoLinkPlant"
/* The GUID: FMI 2.0's guid, or with FMI_VERSION 3 the FMI 3.0 instantiationToken */
#if defined(FMI_VERSION) && FMI_VERSION == 3
#define MODEL_GUID "{8198e195-898c-4c51-9802-46002eceaa64}"
#else
#define MODEL_GUID "{6cd74f08-d197-480e-a14a-3f2360b1a615}"
#endif
#define STRING_SIZE 256
#define MAX_N2 500
#define N_VARIABLES 30

enum { R_M1, R_M2, R_L1, R_L2, R_LC1, R_LC2, R_I1, R_I2, R_G, R_Q_START_1, R_Q_START_2, R_QD_START_1, R_QD_START_2, R_TAU_MAX_1, R_TAU_MAX_2, R_RTOL, R_ATOL, R_TAU_1, R_TAU_2, R_Q_1, R_QD_1, R_Q_2, R_QD_2, R_TAU_APPLIED_1, R_TAU_APPLIED_2, R_ENERGY, N_REALS };
enum { I_SUBSTEPS, I_STATUS, N_INTEGERS };
enum { B_SATURATE, N_BOOLEANS };
enum { S_INTEGRATOR, N_STRINGS };

typedef struct {
    double r[N_REALS + 1];          /* + 1: no array is empty */
    int i[N_INTEGERS + 1];
    int b[N_BOOLEANS + 1];
    char s[N_STRINGS + 1][STRING_SIZE];
    unsigned char given[N_VARIABLES];  /* by value reference: set by the host or the configuration */
} values;

static const variable_info VARIABLES[N_VARIABLES] = {
    {"m1", TYPE_REAL, R_M1, CAUSALITY_PARAMETER},  /* vr 0 */
    {"m2", TYPE_REAL, R_M2, CAUSALITY_PARAMETER},  /* vr 1 */
    {"l1", TYPE_REAL, R_L1, CAUSALITY_PARAMETER},  /* vr 2 */
    {"l2", TYPE_REAL, R_L2, CAUSALITY_PARAMETER},  /* vr 3 */
    {"lc1", TYPE_REAL, R_LC1, CAUSALITY_PARAMETER},  /* vr 4 */
    {"lc2", TYPE_REAL, R_LC2, CAUSALITY_PARAMETER},  /* vr 5 */
    {"I1", TYPE_REAL, R_I1, CAUSALITY_PARAMETER},  /* vr 6 */
    {"I2", TYPE_REAL, R_I2, CAUSALITY_PARAMETER},  /* vr 7 */
    {"g", TYPE_REAL, R_G, CAUSALITY_PARAMETER},  /* vr 8 */
    {"q_start[1]", TYPE_REAL, R_Q_START_1, CAUSALITY_PARAMETER},  /* vr 9 */
    {"q_start[2]", TYPE_REAL, R_Q_START_2, CAUSALITY_PARAMETER},  /* vr 10 */
    {"qd_start[1]", TYPE_REAL, R_QD_START_1, CAUSALITY_PARAMETER},  /* vr 11 */
    {"qd_start[2]", TYPE_REAL, R_QD_START_2, CAUSALITY_PARAMETER},  /* vr 12 */
    {"tau_max[1]", TYPE_REAL, R_TAU_MAX_1, CAUSALITY_PARAMETER},  /* vr 13 */
    {"tau_max[2]", TYPE_REAL, R_TAU_MAX_2, CAUSALITY_PARAMETER},  /* vr 14 */
    {"saturate", TYPE_BOOLEAN, B_SATURATE, CAUSALITY_PARAMETER},  /* vr 15 */
    {"integrator", TYPE_STRING, S_INTEGRATOR, CAUSALITY_PARAMETER},  /* vr 16 */
    {"substeps", TYPE_INTEGER, I_SUBSTEPS, CAUSALITY_PARAMETER},  /* vr 17 */
    {"rtol", TYPE_REAL, R_RTOL, CAUSALITY_PARAMETER},  /* vr 18 */
    {"atol", TYPE_REAL, R_ATOL, CAUSALITY_PARAMETER},  /* vr 19 */
    {"tau[1]", TYPE_REAL, R_TAU_1, CAUSALITY_INPUT},  /* vr 20 */
    {"tau[2]", TYPE_REAL, R_TAU_2, CAUSALITY_INPUT},  /* vr 21 */
    {"q[1]", TYPE_REAL, R_Q_1, CAUSALITY_OUTPUT},  /* vr 22 */
    {"qd[1]", TYPE_REAL, R_QD_1, CAUSALITY_OUTPUT},  /* vr 23 */
    {"q[2]", TYPE_REAL, R_Q_2, CAUSALITY_OUTPUT},  /* vr 24 */
    {"qd[2]", TYPE_REAL, R_QD_2, CAUSALITY_OUTPUT},  /* vr 25 */
    {"tau_applied[1]", TYPE_REAL, R_TAU_APPLIED_1, CAUSALITY_OUTPUT},  /* vr 26 */
    {"tau_applied[2]", TYPE_REAL, R_TAU_APPLIED_2, CAUSALITY_OUTPUT},  /* vr 27 */
    {"energy", TYPE_REAL, R_ENERGY, CAUSALITY_OUTPUT},  /* vr 28 */
    {"status", TYPE_INTEGER, I_STATUS, CAUSALITY_OUTPUT},  /* vr 29 */
};

static inline void start_values(values *v)
{
    v->r[R_M1] = 10.0;
    v->r[R_M2] = 5.0;
    v->r[R_L1] = 1.0;
    v->r[R_L2] = 1.0;
    v->r[R_LC1] = 0.5;
    v->r[R_LC2] = 0.5;
    v->r[R_I1] = 0.833;
    v->r[R_I2] = 0.417;
    v->r[R_G] = 9.8;
    v->r[R_Q_START_1] = 0.0;
    v->r[R_Q_START_2] = 0.0;
    v->r[R_QD_START_1] = 0.0;
    v->r[R_QD_START_2] = 0.0;
    v->r[R_TAU_MAX_1] = 200.0;
    v->r[R_TAU_MAX_2] = 100.0;
    v->b[B_SATURATE] = 1;
    copy_string(v->s[S_INTEGRATOR], "rk8");
    v->i[I_SUBSTEPS] = 1;
    v->r[R_RTOL] = 1e-10;
    v->r[R_ATOL] = 1e-12;
    v->r[R_TAU_1] = 0.0;
    v->r[R_TAU_2] = 0.0;
    v->r[R_Q_1] = 0.0;
    v->r[R_QD_1] = 0.0;
    v->r[R_Q_2] = 0.0;
    v->r[R_QD_2] = 0.0;
    v->r[R_TAU_APPLIED_1] = 0.0;
    v->r[R_TAU_APPLIED_2] = 0.0;
    v->r[R_ENERGY] = NAN;
    v->i[I_STATUS] = -1;
}

/* The parameters' checks, in the order the Python construction runs them: 1 and the message
   in out at the first that fails. */
static inline int check_parameters(const values *v, message_buffer *out)
{
    return check_real(out, "m1", v->r[R_M1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "m2", v->r[R_M2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "l1", v->r[R_L1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "l2", v->r[R_L2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "lc1", v->r[R_LC1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "lc2", v->r[R_LC2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "I1", v->r[R_I1], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "I2", v->r[R_I2], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_real(out, "g", v->r[R_G], 1, 0.0, 1, 0, 0.0, "> 0")
        || check_arm_lengths(out, v->r[R_LC1], v->r[R_L1], v->r[R_LC2], v->r[R_L2])
        || check_real(out, "q_start[1]", v->r[R_Q_START_1], 1, -6.283185307179586, 0, 1, 6.283185307179586, ">= -6.28319 and <= 6.28319")
        || check_real(out, "q_start[2]", v->r[R_Q_START_2], 1, -6.283185307179586, 0, 1, 6.283185307179586, ">= -6.28319 and <= 6.28319")
        || check_real(out, "qd_start[1]", v->r[R_QD_START_1], 1, -1000.0, 0, 1, 1000.0, ">= -1000 and <= 1000")
        || check_real(out, "qd_start[2]", v->r[R_QD_START_2], 1, -1000.0, 0, 1, 1000.0, ">= -1000 and <= 1000")
        || check_real(out, "tau_max[1]", v->r[R_TAU_MAX_1], 1, 0.0, 1, 1, 1000000.0, "> 0 and <= 1e+06")
        || check_real(out, "tau_max[2]", v->r[R_TAU_MAX_2], 1, 0.0, 1, 1, 1000000.0, "> 0 and <= 1e+06")
        || check_string(out, "integrator", v->s[S_INTEGRATOR], (const char *const[]){"rk8", "rk4", NULL}, "one of rk8, rk4")
        || check_integer(out, "substeps", v->i[I_SUBSTEPS], 1, 1, 0, 1, 1000, ">= 1 and <= 1000")
        || check_real(out, "rtol", v->r[R_RTOL], 1, 1e-13, 0, 1, 0.1, ">= 1e-13 and <= 0.1")
        || check_real(out, "atol", v->r[R_ATOL], 1, 1e-14, 0, 1, 1.0, ">= 1e-14 and <= 1");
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
    {"", 0, 0, 0.0},
};
#define N_REFERENCE_DEFAULTS 0

static const char *const TABLEAU_NAMES[] = {"rk4", "rk8"};
static const rk_tableau *const TABLEAUS[] = {&TABLEAU_RK4, &TABLEAU_RK8};
#define N_TABLEAUS 2

#endif
