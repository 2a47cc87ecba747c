/* The controller's setup in C: what FlMpcController.__init__ computes with numpy for the compiled step. */
#ifndef MPC_SETUP_H
#define MPC_SETUP_H

/* controller_fmu.prediction.prediction_matrices: y(k+N1..k+N2) = F z(k) + H V; F is rows x 4 and H rows x n,
   row-major, rows = 2 (N2 - N1 + 1), n = 2 Nu; hold: the last move held to N2 (tail "hold"), else v = 0 after. */
void prediction_matrices(double Ts, int N1, int N2, int Nu, int hold, double *F, double *H);

/* The unconstrained minimum's gain [K, -K F] (n x (rows + 4), row-major) and the LDP's metric
   W = (Gamma^T Gamma)^-1 (n x n) for Gamma = [H; sqrt(lambda) I], K = W H^T: core.FlMpcController.__init__
   (K = pinv(Gamma)[:, :rows]) and qp.LdpSolver.__init__ (metric). Through the Cholesky factor of
   Gamma^T Gamma = H^T H + lambda I; work holds n x n doubles. Returns 0 if Gamma^T Gamma is not positive
   definite to working precision, else 1. */
int mpc_gain(int rows, int n, const double *F, const double *H, double lam, double *gain, double *metric,
             double *work);

#endif
