/* The controller's step in C (FL, mapping, prediction, LDP/NNLS): controller_fmu/native.py loads it
   through ctypes, plant_fmu/native.py finds the library (bundled with the plant's step).

   A transcription of the pure-Python step, which stays the reference and the fallback: core.py
   (FlMpcController.step with solver ldp), mappings.py, prediction.py, qp.py (LdpSolver) and nnls.py
   (nnls_gram). Each function below names the Python function it follows, in the same order of
   operations, so that the results agree to round-off (tests/core/test_controller_native.py: within
   a bound it derives); they are not bit-identical because numpy's BLAS (the unconstrained minimum,
   W A^T) sums in another order, per CPU, and math.hypot is not the C library's. Build without -ffast-math.

   The caller (native.py) owns the matrices: the controller struct points at them. */
#include <math.h>

#include "arm_model.h"

#define MAX_MOVES 16                /* native.MAX_MOVES: Nu <= MAX_MOVES; beyond, the Python step runs */
#define MAX_N (2 * MAX_MOVES)       /* entries of V */
#define MAX_ROWS (2 * MAX_N)        /* rows of S = [A; -A] */

#define LARGEST 1e150               /* core.LARGEST */
#define FEASIBILITY_TOL 1e-9        /* qp.FEASIBILITY_TOL */
#define INFEASIBILITY_TOL 1e-10     /* qp.INFEASIBILITY_TOL */
#define ACCURATE_RHO 1e-3           /* qp.ACCURATE_RHO */
#define SOLUTION_TOL 1e-7           /* qp.SOLUTION_TOL */
#define DUAL_TOL (100 * 2.220446049250313e-16)  /* nnls.DUAL_TOL */
#define RANK_TOL 1e-14              /* nnls.RANK_TOL */

enum technique { UNCONSTRAINED, TECH1, TECH2, VARIABLE };
enum mapping { BOX, DECOUPLED, EXACT };
enum reference_kind { STEP, SQUARE, SINE };
/* What a step returns: >= 0 the moves' constraints dropped (status OK or RELAXED), < 0 why the safe
   torque is due (core.COMPILED_FAILURES). */
enum failure { NON_FINITE_STATE = -1, NON_FINITE_REFERENCE = -2, BEYOND_LARGEST = -3, BOUNDS_OVERFLOW = -4,
               SOLVER_ERROR = -5, NON_FINITE_MOVE = -6, INFEASIBLE_FIRST = -7 };
enum qp_status { OPTIMAL, INFEASIBLE, ERROR };

typedef struct {
    double arm[6];                  /* H11, H22, H12, h, g11, g22 (plant_fmu.model.ArmCoefficients) */
    double tau_lb[2], tau_ub[2];
    double Ts;
    int moves;                      /* Nu */
    int outputs;                    /* N2 - N1 + 1 */
    int technique, mapping;
    const double *gain;             /* [K, -K F]: 2 Nu rows of 2 outputs + 4 (core.FlMpcController.__init__) */
    const double *metric;           /* W = (Gamma^T Gamma)^-1, 2 Nu x 2 Nu */
    double *reference_and_state;    /* [r(k+N1..k+N2) row by row; z]: the rows are the caller's or twolink_reference's */
    int reference_kind;             /* the built-in generator (controller_fmu.reference) */
    double amplitude[2], offset[2], period;
    const int *preview_steps;       /* row i of the cost is r((k + preview_steps[i]) Ts) */
    double previous_moves[MAX_N];   /* what changes between steps: the last optimal moves */
    int active[MAX_ROWS];           /* and the LDP's last active set, the NNLS's warm start */
    int n_active;
} controller;

typedef struct { double M[2][2], lower[2], upper[2]; int identity; } move_constraints;

#define INTERFACE_VERSION 2          /* native.INTERFACE_VERSION: bump on any change of the interface's meaning */

int twolink_controller_layout(int *max_moves, int *version)
{
    *max_moves = MAX_MOVES;
    *version = INTERFACE_VERSION;
    return (int)sizeof(controller);
}

/* -- reference.py: ReferenceGenerator.at, one time -------------------------------------------- */

static void reference_at(const controller *c, double time, double *r)
{
    double shape = 1.0;
    if (c->reference_kind != STEP) {
        double phase = time / c->period;
        shape = c->reference_kind == SQUARE ? (phase - floor(phase) < 0.5 ? 1.0 : -1.0)
                                            : sin(2.0 * 3.141592653589793 * phase);
    }
    r[0] = c->offset[0] + c->amplitude[0] * shape;
    r[1] = c->offset[1] + c->amplitude[1] * shape;
}

/* ReferenceGenerator.sample_preview: sample k's cost rows r((k + preview_steps[i]) Ts) into reference_and_state,
   and r(k Ts) into now; each time one product (k + j) Ts, never a host's time (core.sample_instant). */
void twolink_reference(controller *c, long long k, double *now)
{
    reference_at(c, (double)k * c->Ts, now);
    for (int i = 0; i < c->outputs; i++)
        reference_at(c, (double)(k + c->preview_steps[i]) * c->Ts, c->reference_and_state + 2 * i);
}

/* -- mappings.py (the linearizing law: arm_model.h) -------------------------------------------- */

static void inverse_entries(double beta[2][2], const double *alpha, double *b, double *a)  /* _inverse_entries */
{
    double inv_det = 1.0 / (beta[0][0] * beta[1][1] - beta[0][1] * beta[1][0]);
    b[0] = beta[1][1] * inv_det; b[1] = -beta[0][1] * inv_det; b[2] = -beta[1][0] * inv_det; b[3] = beta[0][0] * inv_det;
    a[0] = -(b[0] * alpha[0] + b[1] * alpha[1]);
    a[1] = -(b[2] * alpha[0] + b[3] * alpha[1]);
}

static void product_range(double b, double lo, double hi, double *low, double *high)  /* min, max of b tau */
{
    if (b >= 0) { *low = b * lo; *high = b * hi; }
    else { *low = b * hi; *high = b * lo; }
}

static void bounding_box(const controller *c, double beta[2][2], const double *alpha, double *lower, double *upper)
{
    double b[4], a[2], lo[4], hi[4];
    inverse_entries(beta, alpha, b, a);
    for (int k = 0; k < 4; k++)
        product_range(b[k], c->tau_lb[k % 2], c->tau_ub[k % 2], &lo[k], &hi[k]);
    lower[0] = a[0] + lo[0] + lo[1]; lower[1] = a[1] + lo[2] + lo[3];
    upper[0] = a[0] + hi[0] + hi[1]; upper[1] = a[1] + hi[2] + hi[3];
}

static void decoupled(const controller *c, double beta[2][2], const double *alpha, move_constraints *m)
{
    double b[4], a[2], d[2];
    inverse_entries(beta, alpha, b, a);
    double mean = 0.5 * (b[0] + b[3]), radius = hypot(0.5 * (b[0] - b[3]), b[1]);  /* decoupling_eigenvalues */
    d[0] = b[0] > b[3] ? mean + radius : mean - radius;
    d[1] = b[0] > b[3] ? mean - radius : mean + radius;
    for (int i = 0; i < 2; i++) {
        double p = d[i] * c->tau_lb[i], q = d[i] * c->tau_ub[i];  /* sorted((p, q)) */
        m->lower[i] = a[i] + (q < p ? q : p);
        m->upper[i] = a[i] + (q < p ? p : q);
    }
}

static void map_torque_box(const controller *c, double beta[2][2], const double *alpha, move_constraints *m)
{
    m->identity = c->mapping != EXACT;
    if (m->identity) {
        m->M[0][0] = 1.0; m->M[0][1] = 0.0; m->M[1][0] = 0.0; m->M[1][1] = 1.0;
        if (c->mapping == BOX)
            bounding_box(c, beta, alpha, m->lower, m->upper);
        else
            decoupled(c, beta, alpha, m);
        return;
    }
    for (int i = 0; i < 2; i++) {
        m->M[i][0] = beta[i][0]; m->M[i][1] = beta[i][1];
        m->lower[i] = c->tau_lb[i] - alpha[i];
        m->upper[i] = c->tau_ub[i] - alpha[i];
    }
}

/* core.FlMpcController._move_constraints; the variable technique's states by prediction.advance. */
static int move_constraints_of(const controller *c, const double *z, double beta[2][2], const double *alpha,
                               move_constraints *out)
{
    if (c->technique == UNCONSTRAINED)
        return 0;
    map_torque_box(c, beta, alpha, &out[0]);
    if (c->technique == TECH2)
        return 1;
    if (c->technique == TECH1) {
        for (int j = 1; j < c->moves; j++)
            out[j] = out[0];
        return c->moves;
    }
    double zj[4] = {z[0], z[1], z[2], z[3]}, half_Ts2 = 0.5 * c->Ts * c->Ts;
    for (int j = 1; j < c->moves; j++) {
        const double *v = c->previous_moves + 2 * j;
        double next[4] = {zj[0] + c->Ts * zj[2] + half_Ts2 * v[0], zj[1] + c->Ts * zj[3] + half_Ts2 * v[1],
                          zj[2] + c->Ts * v[0], zj[3] + c->Ts * v[1]};
        double x[4] = {next[0], next[2], next[1], next[3]}, b[2][2], a[2];
        for (int k = 0; k < 4; k++)
            zj[k] = next[k];
        arm_linearizing_terms(c->arm, x, b, a);
        map_torque_box(c, b, a, &out[j]);
    }
    return c->moves;
}

/* -- nnls.py: nnls_gram on a Gram matrix of m <= MAX_ROWS columns --------------------------- */

/* The m x m matrices are row-major arrays sized by m on the stack (a few kB at Nu = 2). */
typedef struct {
    int m;
    const double *gram;                 /* E^T E */
    const double *etf;                  /* E^T f */
    double *chol;                       /* row i: the Cholesky factor's row of passive[i], entries 0..i */
    int passive[MAX_ROWS], n_passive;
} passive_set;

static int contains(const int *list, int n, int j)
{
    for (int i = 0; i < n; i++)
        if (list[i] == j) return 1;
    return 0;
}

static double python_min(const double *s, int n)  /* min(s) as Python's: a later item replaces it if smaller */
{
    double lowest = s[0];
    for (int i = 1; i < n; i++)
        if (s[i] < lowest) lowest = s[i];
    return lowest;
}

static int append_column(passive_set *p, int t)  /* _append: grows the factor by column t; 0 if dependent */
{
    int m = p->m;
    const double *row = p->gram + t * m;
    double *l = p->chol + p->n_passive * m;
    double d2 = row[t];
    for (int i = 0; i < p->n_passive; i++) {
        double acc = row[p->passive[i]];
        for (int k = 0; k < i; k++)
            acc -= p->chol[i * m + k] * l[k];
        acc /= p->chol[i * m + i];
        l[i] = acc;
        d2 -= acc * acc;
    }
    if (d2 <= RANK_TOL * row[t])
        return 0;
    l[p->n_passive] = sqrt(d2);
    p->passive[p->n_passive++] = t;
    return 1;
}

static void factor(passive_set *p, const int *columns, int n)  /* _factor: rebuilt from these columns */
{
    p->n_passive = 0;
    for (int i = 0; i < n; i++)
        append_column(p, columns[i]);
}

static void solve_passive(const passive_set *p, const double *rhs, double *s)  /* _solve */
{
    int n = p->n_passive, m = p->m;
    const double *L = p->chol;
    for (int i = 0; i < n; i++) {
        double acc = rhs[p->passive[i]];
        for (int k = 0; k < i; k++)
            acc -= L[i * m + k] * s[k];
        s[i] = acc / L[i * m + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double acc = s[i];
        for (int k = i + 1; k < n; k++)
            acc -= L[k * m + i] * s[k];
        s[i] = acc / L[i * m + i];
    }
}

static void primal_dual(const passive_set *p, const double *s, double *x, double *w)  /* _primal_dual */
{
    for (int i = 0; i < p->m; i++) {
        x[i] = 0.0;
        w[i] = p->etf[i];
    }
    for (int k = 0; k < p->n_passive; k++) {
        int j = p->passive[k];
        x[j] = s[k];
        for (int i = 0; i < p->m; i++)
            w[i] = w[i] - p->gram[j * p->m + i] * s[k];
    }
}

static int entering(const passive_set *p, const double *w, double dual_tol2, const int *rejected, int n_rejected)
{
    int best = -1;
    double best_w = 0.0;
    for (int j = 0; j < p->m; j++)
        if (w[j] > best_w && w[j] * w[j] > dual_tol2 * p->gram[j * p->m + j] && !contains(p->passive, p->n_passive, j)
                && !contains(rejected, n_rejected, j)) {
            best = j;
            best_w = w[j];
        }
    return best;
}

static void step_to_boundary(passive_set *p, double *x, const double *s)  /* _step_to_boundary */
{
    double alpha = 0.0;
    int blocking = -1;
    for (int k = 0; k < p->n_passive; k++) {     /* min over (alpha, j) tuples, as Python compares them */
        int j = p->passive[k];
        if (!(s[k] <= 0.0)) continue;
        double a = x[j] / (x[j] - s[k]);
        if (blocking < 0 || (a == alpha ? j < blocking : a < alpha)) {
            alpha = a;
            blocking = j;
        }
    }
    for (int k = 0; k < p->n_passive; k++) {
        int j = p->passive[k];
        x[j] += alpha * (s[k] - x[j]);
        if (x[j] <= 0.0) x[j] = 0.0;
    }
    x[blocking] = 0.0;
}

/* nnls_gram with fnorm 1 and the default iteration cap: 1 if converged; x and p->passive. */
static int nnls_gram(passive_set *p, const int *start, int n_start, double *x)
{
    int m = p->m, max_iter = 3 * m + 10, rejected[MAX_ROWS], n_rejected = 0, kept[MAX_ROWS], n_kept = 0;
    double dual_tol2 = DUAL_TOL * DUAL_TOL, w[MAX_ROWS], s[MAX_ROWS];
    for (int i = 0; i < n_start; i++)                                /* _initial */
        if (start[i] < m) kept[n_kept++] = start[i];
    p->n_passive = 0;
    if (n_kept) {
        factor(p, kept, n_kept);
        solve_passive(p, p->etf, s);
        if (!(p->n_passive && python_min(s, p->n_passive) > 0.0))
            p->n_passive = 0;
    }
    if (p->n_passive) {
        primal_dual(p, s, x, w);
    } else {
        for (int i = 0; i < m; i++) { x[i] = 0.0; w[i] = p->etf[i]; }
    }
    int iterations = p->n_passive ? 1 : 0;
    for (;;) {
        int t = entering(p, w, dual_tol2, rejected, n_rejected);
        if (t < 0)
            return 1;
        if (iterations >= max_iter)
            return 0;
        if (!append_column(p, t)) {
            rejected[n_rejected++] = t;
            continue;
        }
        ++iterations;
        solve_passive(p, p->etf, s);
        if (s[p->n_passive - 1] <= 0.0) {            /* roundoff: the entering column must grow */
            p->n_passive--;
            rejected[n_rejected++] = t;
            continue;
        }
        while (p->n_passive && python_min(s, p->n_passive) <= 0.0) {  /* back to the boundary */
            if (iterations >= max_iter)
                return 0;
            step_to_boundary(p, x, s);
            n_kept = 0;
            for (int k = 0; k < p->n_passive; k++)
                if (x[p->passive[k]] > 0.0) kept[n_kept++] = p->passive[k];
            factor(p, kept, n_kept);
            ++iterations;
            solve_passive(p, p->etf, s);
        }
        primal_dual(p, s, x, w);
        n_rejected = 0;
    }
}

/* -- qp.py: LdpSolver.solve on moves whose M are 2x2 blocks of A -------------------------------- */

static void move_violations(const double *v, const move_constraints *moves, int k, double *violation, double *h)
{
    for (int j = 0; j < k; j++) {
        const move_constraints *c = &moves[j];
        double v1 = v[2 * j], v2 = v[2 * j + 1];
        double a1 = c->M[0][0] * v1 + c->M[0][1] * v2, a2 = c->M[1][0] * v1 + c->M[1][1] * v2;
        violation[2 * j] = c->lower[0] - a1;
        violation[2 * j + 1] = c->lower[1] - a2;
        violation[2 * k + 2 * j] = a1 - c->upper[0];
        violation[2 * k + 2 * j + 1] = a2 - c->upper[1];
        h[2 * j] = c->lower[0];
        h[2 * j + 1] = c->lower[1];
        h[2 * k + 2 * j] = -c->upper[0];
        h[2 * k + 2 * j + 1] = -c->upper[1];
    }
}

static int satisfied(const double *violation, const double *h, int rows, double tol)
{
    for (int i = 0; i < rows; i++)
        if (!(violation[i] <= tol * (1.0 + fabs(h[i]))))
            return 0;
    return 1;
}

/* The LDP of a v0 outside the k moves' constraints (LdpSolver._solve_ldp): status, v. */
static int solve_ldp(controller *c, const double *v0, const move_constraints *moves, int k, const double *violation,
                     const double *h, double *v)
{
    int n = 2 * c->moves, half = 2 * k, m = 2 * half, active_count;
    double metric_at[n][half], ggt[m * m], gram[m * m], chol[m * m], cvec[MAX_ROWS];  /* half >= 2 here */
    double x[MAX_ROWS], multipliers[MAX_ROWS], residual[MAX_ROWS];
    for (int r = 0; r < n; r++)                                      /* W A^T, A block diagonal */
        for (int col = 0; col < half; col++) {
            const double *M = moves[col / 2].M[col % 2];
            int q = col / 2 * 2;
            metric_at[r][col] = c->metric[r * n + q] * M[0] + c->metric[r * n + q + 1] * M[1];
        }
    for (int a = 0; a < half; a++)                                   /* G G^T = [[P, -P], [-P, P]], P = A W A^T */
        for (int col = 0; col < half; col++) {
            const double *M = moves[a / 2].M[a % 2];
            int q = a / 2 * 2;
            double pv = M[0] * metric_at[q][col] + M[1] * metric_at[q + 1][col];
            ggt[a * m + col] = pv; ggt[(a + half) * m + col + half] = pv;
            ggt[a * m + col + half] = -pv; ggt[(a + half) * m + col] = -pv;
        }
    double scale = 0.0;                                              /* _ldp_scale */
    int scaled = 0;
    for (int i = 0; i < m; i++)
        if (violation[i] > 0.0 && ggt[i * m + i] > 0.0) {
            double distance = violation[i] / sqrt(ggt[i * m + i]);
            if (!scaled || distance > scale) { scale = distance; scaled = 1; }
        }
    if (!scaled) scale = 1.0;
    if (!isfinite(scale))
        return ERROR;
    for (int i = 0; i < m; i++)
        cvec[i] = violation[i] / scale;
    for (int i = 0; i < m; i++)
        for (int j = 0; j < m; j++)
            gram[i * m + j] = ggt[i * m + j] + cvec[i] * cvec[j];
    passive_set p = {.m = m, .gram = gram, .etf = cvec, .chol = chol};
    int converged = nnls_gram(&p, c->active, c->n_active, x);
    double sum = 0.0;
    for (int i = 0; i < m; i++)
        sum += cvec[i] * x[i];
    double rho = 1.0 - sum;
    if (!converged || !isfinite(rho))
        return ERROR;
    if (rho <= INFEASIBILITY_TOL)
        return INFEASIBLE;
    if (rho >= ACCURATE_RHO) {
        for (int i = 0; i < m; i++)
            multipliers[i] = x[i] * (scale / rho);
    } else {                                                         /* _active_set_multipliers */
        passive_set q = {.m = m, .gram = ggt, .etf = violation, .chol = gram};  /* gram is no longer needed */
        double mu[MAX_ROWS];
        factor(&q, p.passive, p.n_passive);
        solve_passive(&q, violation, mu);
        if (q.n_passive == 0)           /* Python: min() of nothing raises, the step sends the safe torque */
            return ERROR;
        if (python_min(mu, q.n_passive) < 0.0)
            return INFEASIBLE;
        for (int i = 0; i < m; i++) multipliers[i] = 0.0;
        for (int i = 0; i < q.n_passive; i++) multipliers[q.passive[i]] = mu[i];
    }
    for (int i = 0; i < m; i++) residual[i] = violation[i];          /* h - S v = h~ - G G^T mu */
    for (int j = 0; j < m; j++) {
        double weight = -multipliers[j];
        if (weight != 0.0)
            for (int i = 0; i < m; i++) residual[i] = residual[i] + weight * ggt[j * m + i];
    }
    if (!satisfied(residual, h, m, SOLUTION_TOL))
        return INFEASIBLE;
    active_count = p.n_passive;
    for (int i = 0; i < active_count; i++) c->active[i] = p.passive[i];
    c->n_active = active_count;
    for (int i = 0; i < n; i++) v[i] = v0[i];                        /* v = v0 + W S^T mu */
    for (int j = 0; j < m; j++) {
        double weight = multipliers[j];
        if (weight != 0.0)
            for (int i = 0; i < n; i++)
                v[i] = v[i] + weight * (j < half ? metric_at[i][j] : -metric_at[i][j - half]);
    }
    return OPTIMAL;
}

static int ldp_solve(controller *c, const double *v0, const move_constraints *moves, int k, double *v)
{
    double violation[MAX_ROWS], h[MAX_ROWS];
    move_violations(v0, moves, k, violation, h);
    if (satisfied(violation, h, 4 * k, FEASIBILITY_TOL)) {
        for (int i = 0; i < 2 * c->moves; i++) v[i] = v0[i];
        return OPTIMAL;
    }
    return solve_ldp(c, v0, moves, k, violation, h, v);
}

/* -- core.py: FlMpcController.step ---------------------------------------------------------- */

static double clip(double t, double lb, double ub)  /* min(max(t, lb), ub) as Python evaluates it */
{
    double low = lb > t ? lb : t;
    return ub < low ? ub : low;
}

/* One step from x (the state to control) and the cost's rows in reference_and_state: the number of moves
   whose constraints were dropped (>= 0) and out = [tau, tau_mpc, v, v_lb, v_ub, violation] (11 floats),
   or a failure (< 0: the caller sends the safe torque). */
int twolink_controller_step(controller *c, const double *x, double *out)
{
    int n = 2 * c->moves, columns = 2 * c->outputs + 4, k, n_dropped;
    double beta[2][2], alpha[2], v0[MAX_N], v[MAX_N], *rz = c->reference_and_state;
    move_constraints moves[MAX_MOVES];
    if (!(isfinite(x[0]) && isfinite(x[1]) && isfinite(x[2]) && isfinite(x[3])))
        return NON_FINITE_STATE;
    arm_linearizing_terms(c->arm, x, beta, alpha);                  /* eq. (21) */
    double *z = rz + 2 * c->outputs;                                 /* eq. (19) */
    z[0] = x[0]; z[1] = x[2]; z[2] = x[1]; z[3] = x[3];
    for (int i = 0; i < columns; i++)                                /* _unconstrained_minimum */
        if (!(fabs(rz[i]) < LARGEST)) {
            for (int j = 0; j < 2 * c->outputs; j++)
                if (!isfinite(rz[j])) return NON_FINITE_REFERENCE;
            return BEYOND_LARGEST;
        }
    for (int i = 0; i < n; i++) {
        double acc = 0.0;
        for (int j = 0; j < columns; j++)
            acc += c->gain[i * columns + j] * rz[j];
        v0[i] = acc;
    }
    k = move_constraints_of(c, z, beta, alpha, moves);
    double total = 0.0;                                              /* _finite_bounds */
    for (int j = 0; j < k; j++)
        total += moves[j].lower[0] + moves[j].lower[1] - moves[j].upper[0] - moves[j].upper[1];
    if (!isfinite(total))
        return BOUNDS_OVERFLOW;
    for (n_dropped = 0; n_dropped < (k > 1 ? k : 1); n_dropped++) {  /* _solve */
        int status = ldp_solve(c, v0, moves, k - n_dropped, v);
        if (status == OPTIMAL)
            break;
        if (status == ERROR)
            return SOLVER_ERROR;
    }
    if (n_dropped == (k > 1 ? k : 1))
        return INFEASIBLE_FIRST;
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return NON_FINITE_MOVE;
    for (int i = 0; i < n; i++)
        c->previous_moves[i] = v[i];
    double tau_mpc[2] = {beta[0][0] * v[0] + beta[0][1] * v[1] + alpha[0],
                         beta[1][0] * v[0] + beta[1][1] * v[1] + alpha[1]};
    double lower[2] = {-INFINITY, -INFINITY}, upper[2] = {INFINITY, INFINITY};
    if (k > n_dropped) {                                             /* reported_box */
        if (moves[0].identity) {
            lower[0] = moves[0].lower[0]; lower[1] = moves[0].lower[1];
            upper[0] = moves[0].upper[0]; upper[1] = moves[0].upper[1];
        } else {
            bounding_box(c, beta, alpha, lower, upper);
            for (int i = 0; i < 2; i++) tau_mpc[i] = clip(tau_mpc[i], c->tau_lb[i], c->tau_ub[i]);
        }
    }
    for (int i = 0; i < 2; i++) {                                    /* _output */
        out[i] = clip(tau_mpc[i], c->tau_lb[i], c->tau_ub[i]);
        out[2 + i] = tau_mpc[i];
        out[4 + i] = v[i];
        out[6 + i] = lower[i];
        out[8 + i] = upper[i];
    }
    double e1 = fabs(tau_mpc[0] - out[0]), e2 = fabs(tau_mpc[1] - out[1]);
    out[10] = e2 > e1 ? e2 : e1;
    return n_dropped;
}
