/* The controller's setup in C (mpc_setup.h): prediction matrices, the unconstrained minimum's gain and the
   LDP's metric, with a small dense Cholesky factorization of our own (n = 2 Nu <= 32). */
#include <math.h>
#include <string.h>

#include "mpc_setup.h"

/* prediction.prediction_matrices: h(j, i) = C Ad^(j-i) Bd = (Ts^2 / 2 + (j - i) Ts^2) I for j >= i, the double
   integrator's impulse response; the held tail's last column sums h(j, n) for n = Nu .. j; F's block C Ad^j. */
void prediction_matrices(double Ts, int N1, int N2, int Nu, int hold, double *F, double *H)
{
    int n = 2 * Nu, rows = 2 * (N2 - N1 + 1);
    memset(F, 0, sizeof(double) * (size_t)rows * 4);
    memset(H, 0, sizeof(double) * (size_t)rows * (size_t)n);
    for (int j = N1; j <= N2; j++) {
        int r = 2 * (j - N1);
        for (int axis = 0; axis < 2; axis++) {
            F[(r + axis) * 4 + axis] = 1.0;
            F[(r + axis) * 4 + 2 + axis] = j * Ts;
        }
        for (int i = 1; i <= Nu; i++) {
            double block = 0.0;
            int last = hold && i == Nu ? j : i;
            for (int m = i; m <= last && m <= j; m++)
                block += 0.5 * Ts * Ts + (j - m) * Ts * Ts;
            for (int axis = 0; axis < 2; axis++)
                H[(r + axis) * n + 2 * (i - 1) + axis] = block;
        }
    }
}

/* A = L L^T in place (lower triangle); 0 if a pivot is not positive. */
static int cholesky(double *A, int n)
{
    for (int j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (int k = 0; k < j; k++) d -= A[j * n + k] * A[j * n + k];
        if (!(d > 0.0)) return 0;
        A[j * n + j] = sqrt(d);
        for (int i = j + 1; i < n; i++) {
            double s = A[i * n + j];
            for (int k = 0; k < j; k++) s -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = s / A[j * n + j];
        }
    }
    return 1;
}

/* W = (L L^T)^-1, column by column: L y = e_c, L^T w = y. */
static void cholesky_inverse(const double *L, int n, double *W)
{
    double y[64];
    for (int c = 0; c < n; c++) {
        for (int i = 0; i < n; i++) {
            double s = i == c ? 1.0 : 0.0;
            for (int k = 0; k < i; k++) s -= L[i * n + k] * y[k];
            y[i] = s / L[i * n + i];
        }
        for (int i = n - 1; i >= 0; i--) {
            double s = y[i];
            for (int k = i + 1; k < n; k++) s -= L[k * n + i] * W[k * n + c];
            W[i * n + c] = s / L[i * n + i];
        }
    }
}

int mpc_gain(int rows, int n, const double *F, const double *H, double lam, double *gain, double *metric,
             double *work)
{
    int columns = rows + 4;
    for (int a = 0; a < n; a++)                                      /* Gamma^T Gamma = H^T H + lambda I */
        for (int b = 0; b < n; b++) {
            double s = a == b ? lam : 0.0;
            for (int r = 0; r < rows; r++) s += H[r * n + a] * H[r * n + b];
            work[a * n + b] = s;
        }
    if (!cholesky(work, n)) return 0;
    cholesky_inverse(work, n, metric);
    for (int a = 0; a < n; a++) {
        for (int r = 0; r < rows; r++) {                             /* K = W H^T */
            double s = 0.0;
            for (int b = 0; b < n; b++) s += metric[a * n + b] * H[r * n + b];
            gain[a * columns + r] = s;
        }
        for (int col = 0; col < 4; col++) {                          /* -K F */
            double s = 0.0;
            for (int r = 0; r < rows; r++) s += gain[a * columns + r] * F[r * 4 + col];
            gain[a * columns + rows + col] = -s;
        }
    }
    return 1;
}
