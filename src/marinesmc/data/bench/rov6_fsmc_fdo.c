/* rov6_fsmc_fdo.c - marinesmc's C reference: the cost of one closed-loop step of Zhou & Mu's 6-DOF ROV
 * under the fast-reaching-law sliding-mode controller with the fixed-time disturbance observer (FSMC-FDO).
 *
 * `marinesmc bench` builds it with the system compiler (cc -O2) and divides the compiled Python loop's
 * cost per plant step by this program's. One step, dt = 1 ms:
 *
 *   plant      M nu' + C(nu) nu + D(nu) nu + g(eta) = tau,  eta' = J(eta) nu   (zyx Euler angles, NED);
 *              M diagonal (rigid body plus added mass), C(nu) nu with the rigid-body inertias only in its
 *              rotational block (the paper's printed form), D(nu) = diag(D_l + D_q |nu|), g(eta) Fossen's
 *              restoring vector with W = B and the CB 5 cm above the CG;
 *              one classical RK4 step with tau held;
 *   controller e = eta_d - eta, e' = eta_d' - J nu, s = Gamma e + e', s0 = s at the first step,
 *              f(s) = (mu|s0| + |s|) / ((alpha + beta) mu |s0| + alpha |s|)   (0 where the numerator is 0),
 *              tau = n(eta, nu) + M J^-1 (Gamma e' + eta_d'' - J' nu + f k sgn(s) + k tanh(s)) - w_hat,
 *              n = C nu + D nu + g, J^-1 applied by a 6x6 linear solve (Gaussian elimination with
 *              partial pivoting and back substitution);
 *   observer   E = M nu - Upsilon,  w_hat = Z1 E + Z2 sgn(E) + Z3 sig^0.1(E) + Z4 sig^2(E),
 *              Upsilon += dt (tau - n + w_hat)   (explicit Euler; sig^a(x) = sgn(x) |x|^a), evaluated
 *              after the controller at each sample, so that tau uses the previous sample's estimate.
 *
 * Workload: start at rest at the origin (Upsilon(0) = 0 = M nu(0)), no disturbance, reference
 * x, y, z = 2 sin(0.1 t) m and roll, pitch, yaw = 0.2 sin(0.1 t) rad (away from the Euler singularity);
 * nothing is logged.
 *
 * Sources (in the marinesmc repository):
 *   parameters  docs/reproductions/vehicles.md, section (a) (Table 1 of Zhou & Mu 2024);
 *   equations   docs/reproductions/zhou2024.md, sections 2 and 3 (eqs. 29, 38, 41-44), gains of 3.1 and A-7;
 *   kernels     src/marinesmc/vehicles/rigid6.py, src/marinesmc/kinematics.py,
 *               src/marinesmc/controllers/smc.py and common.py (fast reaching law),
 *               src/marinesmc/observers/fdo.py.
 *
 * Build and run:  cc -O2 -o rov6_fsmc_fdo rov6_fsmc_fdo.c -lm && ./rov6_fsmc_fdo [steps, default 200000]
 * Output: "final_state" and the 12 states (eta, nu; SI) in full precision, then "ns_per_step <value>"
 * (wall time of the loop per step). Read the time only as the denominator of a ratio measured in the same
 * run as the Python figure.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define NDOF 6
#define NX (2 * NDOF)

/* ---- the vehicle: Table 1 of Zhou & Mu 2024 (docs/reproductions/vehicles.md, section a) ---- */
static const double MASS = 23.5;                                              /* kg */
static const double GRAVITY = 9.81;                                           /* m/s^2 */
static const double BG = 0.05;                                                /* z_G - z_B, m */
static const double INERTIA[3] = {10.13, 16.48, 17.52};                       /* I_x, I_y, I_z, kg m^2 */
static const double ADDED[NDOF] = {17.25, 20.22, 22.73, 2.65, 1.23, 6.23};    /* -X_udot, ..., -N_rdot */
static const double DAMP_L[NDOF] = {36.27, 43.72, 105.29, 7.86, 8.16, 10.21}; /* -X_u, ..., -N_r */
static const double DAMP_Q[NDOF] = {9.44, 13.53, 35.62, 10.65, 9.23, 102.32}; /* -X_u|u|, ..., -N_r|r| */

/* ---- the controller and the observer (docs/reproductions/zhou2024.md, 3.1 and A-7) ---- */
static const double GAMMA[NDOF] = {26, 5, 1, 15, 27, 16};
static const double K_REACH[NDOF] = {2, 2, 1, 4, 1, 1};
static const double ALPHA[NDOF] = {0.04, 0.01, 0.05, 0.01, 0.01, 0.01};
static const double BETA[NDOF] = {4e5, 4e5, 5e5, 4e5, 5e5, 5e5};
static const double MU = 1e-3;
static const double Z1[NDOF] = {4, 3, 5, 4, 3, 5}, Z4[NDOF] = {2, 1, 2, 2, 1, 2};
static const double Z2 = 0.1, Z3 = 10.0, SIG_DELTA = 0.1;

static const double DT = 1e-3; /* plant and control step, s */

/* the diagonal of M = M_RB + M_A */
static double m_diag[NDOF];

static void init_mass(void) {
  for (int i = 0; i < 3; i++) {
    m_diag[i] = MASS + ADDED[i];
    m_diag[3 + i] = INERTIA[i] + ADDED[3 + i];
  }
}

/* What one pose gives: its trigonometry and J(eta) = diag(R(Theta), T(Theta)). */
typedef struct {
  double cr, sr, cp, sp, cy, sy; /* cos/sin of roll, pitch, yaw */
  double R[3][3], T[3][3];
} Pose;

static void pose_eval(const double *eta, Pose *P) {
  P->cr = cos(eta[3]); P->sr = sin(eta[3]);
  P->cp = cos(eta[4]); P->sp = sin(eta[4]);
  P->cy = cos(eta[5]); P->sy = sin(eta[5]);
  const double cr = P->cr, sr = P->sr, cp = P->cp, sp = P->sp, cy = P->cy, sy = P->sy;
  /* R = Rz(yaw) Ry(pitch) Rx(roll): body to NED */
  P->R[0][0] = cy * cp; P->R[0][1] = cy * sp * sr - sy * cr; P->R[0][2] = cy * sp * cr + sy * sr;
  P->R[1][0] = sy * cp; P->R[1][1] = sy * sp * sr + cy * cr; P->R[1][2] = sy * sp * cr - cy * sr;
  P->R[2][0] = -sp;     P->R[2][1] = cp * sr;                P->R[2][2] = cp * cr;
  /* T: body rates to Euler-angle rates */
  const double tp = sp / cp;
  P->T[0][0] = 1.0; P->T[0][1] = sr * tp;  P->T[0][2] = cr * tp;
  P->T[1][0] = 0.0; P->T[1][1] = cr;       P->T[1][2] = -sr;
  P->T[2][0] = 0.0; P->T[2][1] = sr / cp;  P->T[2][2] = cr / cp;
}

static void mat3_vec(const double A[3][3], const double *v, double *out) {
  for (int i = 0; i < 3; i++) out[i] = A[i][0] * v[0] + A[i][1] * v[1] + A[i][2] * v[2];
}

static void cross3(const double *a, const double *b, double *out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

/* eta' = J(eta) nu */
static void kinematics(const Pose *P, const double *nu, double *eta_dot) {
  mat3_vec(P->R, nu, eta_dot);
  mat3_vec(P->T, nu + 3, eta_dot + 3);
}

/* J'(eta, nu) nu: R S(w) v for the position, (d/dt T) w for the angles */
static void kinematics_rate(const Pose *P, const double *nu, double *out) {
  const double *v = nu, *w = nu + 3;
  double wxv[3];
  cross3(w, v, wxv);
  mat3_vec(P->R, wxv, out);
  const double cr = P->cr, sr = P->sr, cp = P->cp, sp = P->sp;
  const double tp = sp / cp, sec2 = 1.0 / (cp * cp);
  const double roll_rate = w[0] + sr * tp * w[1] + cr * tp * w[2];
  const double pitch_rate = cr * w[1] - sr * w[2];
  out[3] = (cr * tp * roll_rate + sr * sec2 * pitch_rate) * w[1]
         + (-sr * tp * roll_rate + cr * sec2 * pitch_rate) * w[2];
  out[4] = -sr * roll_rate * w[1] - cr * roll_rate * w[2];
  out[5] = (cr / cp * roll_rate + sr * sp * sec2 * pitch_rate) * w[1]
         + (-sr / cp * roll_rate + cr * sp * sec2 * pitch_rate) * w[2];
}

/* n(eta, nu) = C(nu) nu + D(nu) nu + g(eta) */
static void model_forces(const Pose *P, const double *nu, double *n) {
  const double *v = nu, *w = nu + 3;
  double p_lin[3], p_ang[3], c_lin[3], c_a[3], c_b[3];
  for (int i = 0; i < 3; i++) {
    p_lin[i] = m_diag[i] * v[i];   /* (m + M_A) v */
    p_ang[i] = INERTIA[i] * w[i];  /* I_rb w: the printed C(nu) */
  }
  cross3(w, p_lin, c_lin);
  cross3(v, p_lin, c_a);
  cross3(w, p_ang, c_b);
  for (int i = 0; i < 3; i++) {
    n[i] = c_lin[i];
    n[3 + i] = c_a[i] + c_b[i];
  }
  for (int i = 0; i < NDOF; i++) n[i] += (DAMP_L[i] + DAMP_Q[i] * fabs(nu[i])) * nu[i];
  const double restoring = BG * MASS * GRAVITY; /* (z_G - z_B) W */
  n[3] += restoring * P->cp * P->sr;
  n[4] += restoring * P->sp;
}

/* x' = f(x, tau) of the plant */
static void plant_rhs(const double *x, const double *tau, double *dx) {
  Pose P;
  double n[NDOF];
  pose_eval(x, &P);
  kinematics(&P, x + NDOF, dx);
  model_forces(&P, x + NDOF, n);
  for (int i = 0; i < NDOF; i++) dx[NDOF + i] = (tau[i] - n[i]) / m_diag[i];
}

static void rk4_step(double *x, const double *tau, double h) {
  double k1[NX], k2[NX], k3[NX], k4[NX], xs[NX];
  plant_rhs(x, tau, k1);
  for (int i = 0; i < NX; i++) xs[i] = x[i] + 0.5 * h * k1[i];
  plant_rhs(xs, tau, k2);
  for (int i = 0; i < NX; i++) xs[i] = x[i] + 0.5 * h * k2[i];
  plant_rhs(xs, tau, k3);
  for (int i = 0; i < NX; i++) xs[i] = x[i] + h * k3[i];
  plant_rhs(xs, tau, k4);
  for (int i = 0; i < NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* y = A^-1 b for a 6x6 A: Gaussian elimination with partial pivoting, then back substitution (A, b
 * are overwritten) */
static void solve6(double A[NDOF][NDOF], double *b, double *y) {
  for (int col = 0; col < NDOF; col++) {
    int piv = col;
    double big = fabs(A[col][col]);
    for (int r = col + 1; r < NDOF; r++)
      if (fabs(A[r][col]) > big) { big = fabs(A[r][col]); piv = r; }
    if (piv != col) {
      for (int j = col; j < NDOF; j++) { double t = A[col][j]; A[col][j] = A[piv][j]; A[piv][j] = t; }
      double t = b[col]; b[col] = b[piv]; b[piv] = t;
    }
    for (int r = col + 1; r < NDOF; r++) {
      double l = A[r][col] / A[col][col];
      if (l == 0.0) continue;
      for (int j = col + 1; j < NDOF; j++) A[r][j] -= l * A[col][j];
      b[r] -= l * b[col];
    }
  }
  for (int i = NDOF - 1; i >= 0; i--) {
    double acc = b[i];
    for (int j = i + 1; j < NDOF; j++) acc -= A[i][j] * y[j];
    y[i] = acc / A[i][i];
  }
}

static double sign_of(double a) { return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); }

/* the controller's and the observer's memory */
typedef struct {
  double s0[NDOF];      /* the surface at the first step */
  int started;
  double w_hat[NDOF];   /* the observer's estimate, N and N m (body) */
  double upsilon[NDOF]; /* the observer's state, kg m/s and kg m^2/s */
} Loop;

/* the reference at time t: pose, rate and acceleration */
static void reference(double t, double *r, double *rd, double *rdd) {
  const double st = sin(0.1 * t), ct = cos(0.1 * t);
  for (int i = 0; i < NDOF; i++) {
    const double amp = i < 3 ? 2.0 : 0.2; /* m, rad */
    r[i] = amp * st;
    rd[i] = 0.1 * amp * ct;
    rdd[i] = -0.01 * amp * st;
  }
}

/* FSMC: tau from the state x = (eta, nu) at time t; n(eta, nu) is returned for the observer */
static void fsmc(Loop *L, double t, const double *x, double *tau, double *n) {
  const double *eta = x, *nu = x + NDOF;
  double r[NDOF], rd[NDOF], rdd[NDOF], eta_dot[NDOF], jdot_nu[NDOF], a[NDOF], y[NDOF];
  double J[NDOF][NDOF] = {{0}};
  Pose P;
  reference(t, r, rd, rdd);
  pose_eval(eta, &P);
  kinematics(&P, nu, eta_dot);
  kinematics_rate(&P, nu, jdot_nu);
  model_forces(&P, nu, n);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) { J[i][j] = P.R[i][j]; J[3 + i][3 + j] = P.T[i][j]; }
  for (int i = 0; i < NDOF; i++) {
    const double e = r[i] - eta[i], e_dot = rd[i] - eta_dot[i];
    const double s = GAMMA[i] * e + e_dot;
    if (!L->started) L->s0[i] = s;
    const double abs_s = fabs(s), m_s0 = MU * fabs(L->s0[i]);
    const double num = m_s0 + abs_s;
    const double f = num == 0.0 ? 0.0 : num / ((ALPHA[i] + BETA[i]) * m_s0 + ALPHA[i] * abs_s);
    a[i] = GAMMA[i] * e_dot + rdd[i] - jdot_nu[i] + f * K_REACH[i] * sign_of(s) + K_REACH[i] * tanh(s);
  }
  L->started = 1;
  solve6(J, a, y);
  for (int i = 0; i < NDOF; i++) tau[i] = n[i] + m_diag[i] * y[i] - L->w_hat[i];
}

/* FDO: the estimate at the current momentum, then one Euler step of Upsilon */
static void fdo(Loop *L, const double *nu, const double *tau, const double *n) {
  for (int i = 0; i < NDOF; i++) {
    const double E = m_diag[i] * nu[i] - L->upsilon[i];
    const double aE = fabs(E);
    L->w_hat[i] = Z1[i] * E + Z2 * sign_of(E) + Z3 * sign_of(E) * pow(aE, SIG_DELTA) + Z4[i] * E * aE;
    L->upsilon[i] += DT * (tau[i] - n[i] + L->w_hat[i]);
  }
}

int main(int argc, char **argv) {
  const long steps = argc > 1 ? atol(argv[1]) : 200000;
  if (steps < 1) {
    fprintf(stderr, "usage: %s [steps >= 1]\n", argv[0]);
    return 2;
  }
  init_mass();
  double x[NX] = {0}, tau[NDOF], n[NDOF];
  Loop L = {{0}, 0, {0}, {0}};
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (long k = 0; k < steps; k++) {
    fsmc(&L, (double)k * DT, x, tau, n);
    fdo(&L, x + NDOF, tau, n);
    rk4_step(x, tau, DT);
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  const double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  printf("final_state");
  for (int i = 0; i < NX; i++) printf(" %.17g", x[i]);
  printf("\nns_per_step %.1f\n", 1e9 * wall / (double)steps);
  return 0;
}
