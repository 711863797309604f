/* ODIN AUV model: the math of SPEC sec. 2 on plain arrays (see model.h). */
#include "model.h"

#include <math.h>
#include <string.h>

static const double ODIN_PI = 3.141592653589793;

void odin_default_params(OdinParams *p) {
    p->r = DEFAULT_R;
    p->m = DEFAULT_M;
    p->zG = DEFAULT_ZG;
    p->rho = DEFAULT_RHO;
    p->rho_v = DEFAULT_RHO_V;
    p->g = DEFAULT_G;
    p->dt1 = DEFAULT_DT1;
    p->dt2 = DEFAULT_DT2;
    p->d1 = DEFAULT_D1;
    p->d2 = DEFAULT_D2;
    p->R = DEFAULT_R_V;
    p->Rz = DEFAULT_RZ;
    p->thrust_max = DEFAULT_THRUST_MAX;
    p->thrust_tau = DEFAULT_THRUST_TAU;
    p->I_idle = DEFAULT_I_IDLE;
    p->k_I = DEFAULT_K_I;
    p->I_stall = DEFAULT_I_STALL;
}

/* E (6x8) exactly as printed in the paper, s = sin(pi/4). */
void odin_thruster_config(const OdinParams *p, double E[48]) {
    const double s = sin(ODIN_PI / 4.0);
    const double rs = p->R * s;
    const double rz = p->Rz;
    const double e[48] = {
        s,   -s,  -s,  s,   0.0, 0.0, 0.0, 0.0,
        s,   s,   -s,  -s,  0.0, 0.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0, -1.0, -1.0, -1.0, -1.0,
        0.0, 0.0, 0.0, 0.0, rs,  rs,  -rs, -rs,
        0.0, 0.0, 0.0, 0.0, rs,  -rs, -rs, rs,
        rz,  -rz, rz,  -rz, 0.0, 0.0, 0.0, 0.0,
    };
    memcpy(E, e, sizeof(e));
}

/* M = M_RB + M_A with M_A = diag(m_a, m_a, m_a, 0, 0, 0). */
void odin_mass_matrix(const OdinParams *p, double inertia, double added_mass, double M[36]) {
    const double m = p->m;
    const double mz = p->m * p->zG;
    memset(M, 0, 36 * sizeof(double));
    M[0 * 6 + 0] = m + added_mass;
    M[0 * 6 + 4] = mz;
    M[1 * 6 + 1] = m + added_mass;
    M[1 * 6 + 3] = -mz;
    M[2 * 6 + 2] = m + added_mass;
    M[3 * 6 + 1] = -mz;
    M[3 * 6 + 3] = inertia;
    M[4 * 6 + 0] = mz;
    M[4 * 6 + 4] = inertia;
    M[5 * 6 + 5] = inertia;
}

/* Gauss-Jordan elimination with partial pivoting. Returns ODIN_SINGULAR_MASS
 * when a pivot vanishes (relative to the matrix scale) or a result is not finite. */
int odin_invert6(const double A[36], double A_inv[36]) {
    double a[6][12];
    double scale = 0.0;
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            a[i][j] = A[i * 6 + j];
            a[i][6 + j] = (i == j) ? 1.0 : 0.0;
            if (fabs(a[i][j]) > scale) scale = fabs(a[i][j]);
        }
    }
    if (!(scale > 0.0) || !isfinite(scale)) return ODIN_SINGULAR_MASS;
    for (int col = 0; col < 6; col++) {
        int pivot = col;
        for (int i = col + 1; i < 6; i++) {
            if (fabs(a[i][col]) > fabs(a[pivot][col])) pivot = i;
        }
        if (!(fabs(a[pivot][col]) > 1e-12 * scale)) return ODIN_SINGULAR_MASS;
        if (pivot != col) {
            for (int j = 0; j < 12; j++) {
                double t = a[col][j];
                a[col][j] = a[pivot][j];
                a[pivot][j] = t;
            }
        }
        const double inv = 1.0 / a[col][col];
        for (int j = 0; j < 12; j++) a[col][j] *= inv;
        for (int i = 0; i < 6; i++) {
            if (i == col) continue;
            const double f = a[i][col];
            if (f == 0.0) continue;
            for (int j = 0; j < 12; j++) a[i][j] -= f * a[col][j];
        }
    }
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            A_inv[i * 6 + j] = a[i][6 + j];
            if (!isfinite(A_inv[i * 6 + j])) return ODIN_SINGULAR_MASS;
        }
    }
    return ODIN_OK;
}

/* 1 if the symmetric 6x6 A is positive definite (Cholesky succeeds). */
static int positive_definite6(const double A[36]) {
    double L[36] = {0.0};
    for (int j = 0; j < 6; j++) {
        double diag = A[j * 6 + j];
        for (int k = 0; k < j; k++) diag -= L[j * 6 + k] * L[j * 6 + k];
        if (!(diag > 0.0)) return 0;
        L[j * 6 + j] = sqrt(diag);
        for (int i = j + 1; i < 6; i++) {
            double v = A[i * 6 + j];
            for (int k = 0; k < j; k++) v -= L[i * 6 + k] * L[j * 6 + k];
            L[i * 6 + j] = v / L[j * 6 + j];
        }
    }
    return 1;
}

int odin_derive(const OdinParams *p, OdinDerived *d) {
    /* The same formulas, in the same order of operations, as OdinParameters. */
    d->inertia = 8.0 / 15.0 * ODIN_PI * p->rho_v * pow(p->r, 5.0);
    d->added_mass = 2.0 / 3.0 * ODIN_PI * p->rho * pow(p->r, 3.0);
    d->buoyancy = 4.0 / 3.0 * ODIN_PI * pow(p->r, 3.0) * p->rho * p->g;
    d->net_weight = p->m * p->g - d->buoyancy;
    d->zg_weight = p->zG * p->m * p->g;
    odin_mass_matrix(p, d->inertia, d->added_mass, d->mass);
    odin_thruster_config(p, d->E);
    int status = odin_invert6(d->mass, d->mass_inv);
    if (status == ODIN_OK && !positive_definite6(d->mass)) status = ODIN_SINGULAR_MASS;
    d->valid = (status == ODIN_OK);
    return status;
}

/* Sines and cosines of the Euler angles, computed once per evaluation. */
typedef struct {
    double cf, sf, ct, st, cp, sp;
} Trig;

static Trig trig_of(const double eta[6]) {
    Trig t;
    t.cf = cos(eta[3]);
    t.sf = sin(eta[3]);
    t.ct = cos(eta[4]);
    t.st = sin(eta[4]);
    t.cp = cos(eta[5]);
    t.sp = sin(eta[5]);
    return t;
}

/* C(nu) = C_RB(nu) + C_A(nu); C_A uses the added mass m_a (SPEC sec. 2). */
void odin_coriolis_matrix(const OdinParams *p, const OdinDerived *d, const double nu[6],
                          double C[36]) {
    const double u = nu[0], v = nu[1], w = nu[2], pp = nu[3], q = nu[4], r = nu[5];
    const double m = p->m, zg = p->zG, I = d->inertia, ma = d->added_mass;
    const double c[36] = {
        0.0, 0.0, 0.0, m * zg * r, m * w + ma * w, -m * v - ma * v,
        0.0, 0.0, 0.0, -m * w - ma * w, m * zg * r, m * u + ma * u,
        0.0, 0.0, 0.0, m * (v - zg * pp) + ma * v, -m * (u + zg * q) - ma * u, 0.0,
        -m * zg * r, m * w + ma * w, -m * (v - zg * pp) - ma * v, 0.0, I * r, -I * q,
        -m * w - ma * w, -m * zg * r, m * (u + zg * q) + ma * u, -I * r, 0.0, I * pp,
        m * v + ma * v, -m * u - ma * u, 0.0, I * q, -I * pp, 0.0,
    };
    memcpy(C, c, sizeof(c));
}

/* D(nu) = diag(dt1|u| + dt2, ..., d1|p| + d2, ...). */
void odin_damping_diagonal(const OdinParams *p, const double nu[6], double D[6]) {
    for (int i = 0; i < 3; i++) D[i] = p->dt1 * fabs(nu[i]) + p->dt2;
    for (int i = 3; i < 6; i++) D[i] = p->d1 * fabs(nu[i]) + p->d2;
}

static void restoring_trig(const OdinDerived *d, const Trig *t, double G[6]) {
    const double wb = d->net_weight, zgw = d->zg_weight;
    G[0] = wb * t->st;
    G[1] = -wb * t->ct * t->sf;
    G[2] = -wb * t->ct * t->cf;
    G[3] = zgw * t->ct * t->sf;
    G[4] = zgw * t->st;
    G[5] = 0.0;
}

/* G(eta): gravity and buoyancy in the body frame (N, N m). */
void odin_restoring_forces(const OdinDerived *d, const double eta[6], double G[6]) {
    const Trig t = trig_of(eta);
    restoring_trig(d, &t, G);
}

static void nonlinear_trig(const OdinParams *p, const OdinDerived *d, const Trig *t,
                           const double nu[6], double zeta[6]) {
    double C[36], D[6], G[6];
    odin_coriolis_matrix(p, d, nu, C);
    odin_damping_diagonal(p, nu, D);
    restoring_trig(d, t, G);
    for (int i = 0; i < 6; i++) {
        double cn = 0.0;
        for (int j = 0; j < 6; j++) cn += C[i * 6 + j] * nu[j];
        zeta[i] = cn + D[i] * nu[i] + G[i];
    }
}

/* zeta = C(nu) nu + D(nu) nu + G(eta). */
void odin_nonlinear_forces(const OdinParams *p, const OdinDerived *d, const double eta[6],
                           const double nu[6], double zeta[6]) {
    const Trig t = trig_of(eta);
    nonlinear_trig(p, d, &t, nu, zeta);
}

/* cos(theta) > cos(limit); false for a non-finite theta (cos gives NaN). */
static int pitch_ok_cos(double cos_theta) {
    return cos_theta > cos(ODIN_PITCH_LIMIT_RAD); /* folded at compile time */
}

int odin_pitch_ok(double theta) {
    return isfinite(theta) && pitch_ok_cos(cos(theta));
}

static void rotation_trig(const Trig *t, double J1[9]) {
    J1[0] = t->cp * t->ct;
    J1[1] = -t->sp * t->cf + t->cp * t->st * t->sf;
    J1[2] = t->sp * t->sf + t->cp * t->cf * t->st;
    J1[3] = t->sp * t->ct;
    J1[4] = t->cp * t->cf + t->sp * t->st * t->sf;
    J1[5] = -t->cp * t->sf + t->sp * t->cf * t->st;
    J1[6] = -t->st;
    J1[7] = t->ct * t->sf;
    J1[8] = t->ct * t->cf;
}

/* J2 with tan(theta) = sin/cos; the caller has checked the pitch. */
static void euler_rate_trig(const Trig *t, double J2[9]) {
    const double tt = t->st / t->ct;
    J2[0] = 1.0;
    J2[1] = t->sf * tt;
    J2[2] = t->cf * tt;
    J2[3] = 0.0;
    J2[4] = t->cf;
    J2[5] = -t->sf;
    J2[6] = 0.0;
    J2[7] = t->sf / t->ct;
    J2[8] = t->cf / t->ct;
}

/* J1(phi, theta, psi): body to NED rotation. */
void odin_rotation_matrix(const double eta[6], double J1[9]) {
    const Trig t = trig_of(eta);
    rotation_trig(&t, J1);
}

/* J2(phi, theta): body angular velocity to Euler-angle rates. */
int odin_euler_rate_matrix(const double eta[6], double J2[9]) {
    if (!odin_pitch_ok(eta[4])) return ODIN_PITCH_LIMIT;
    const Trig t = trig_of(eta);
    euler_rate_trig(&t, J2);
    return ODIN_OK;
}

double odin_saturate(double cmd, double thrust_max) {
    if (cmd > thrust_max) return thrust_max;
    if (cmd < -thrust_max) return -thrust_max;
    return cmd;
}

int odin_state_count(const OdinParams *p) {
    return p->thrust_tau > 0.0 ? ODIN_NX : ODIN_NX_NO_LAG;
}

/* u_i: the lag state when thrust_tau > 0, else the saturated command. */
double odin_effort_of(const OdinParams *p, const double x[ODIN_NX], const double thrust_cmd[8],
                      int i) {
    return p->thrust_tau > 0.0 ? x[12 + i] : odin_saturate(thrust_cmd[i], p->thrust_max);
}

void odin_thruster_effort(const OdinParams *p, const double x[ODIN_NX],
                          const double thrust_cmd[8], double effort[8]) {
    for (int i = 0; i < 8; i++) effort[i] = odin_effort_of(p, x, thrust_cmd, i);
}

/* efficiency_i * u_i when healthy, exactly 0 in fault modes 1 and 2. */
double odin_thruster_force(double effort, int fault, double efficiency) {
    return (fault == ODIN_FAULT_HEALTHY) ? efficiency * effort : 0.0;
}

void odin_delivered_thrust(const double effort[8], const int fault[8],
                           const double efficiency[8], double F[8]) {
    for (int i = 0; i < 8; i++) F[i] = odin_thruster_force(effort[i], fault[i], efficiency[i]);
}

/* I_idle + k_I |u| (healthy or degraded), I_idle (lost propeller),
 * I_stall if u != 0 else I_idle (jammed). */
double odin_thruster_current(const OdinParams *p, double effort, int fault) {
    if (fault == ODIN_FAULT_LOST_PROPELLER) return p->I_idle;
    if (fault == ODIN_FAULT_JAMMED) return (effort != 0.0) ? p->I_stall : p->I_idle;
    return p->I_idle + p->k_I * fabs(effort);
}

void odin_motor_current(const OdinParams *p, const double effort[8], const int fault[8],
                        double current[8]) {
    for (int i = 0; i < 8; i++) current[i] = odin_thruster_current(p, effort[i], fault[i]);
}

/* C(nu) nu without forming C: the non-zero entries of odin_coriolis_matrix,
 * summed in the same row order. */
static void coriolis_times_nu(const OdinParams *p, const OdinDerived *d, const double nu[6],
                              double cn[6]) {
    const double u = nu[0], v = nu[1], w = nu[2], pp = nu[3], q = nu[4], r = nu[5];
    const double m = p->m, zg = p->zG, I = d->inertia, ma = d->added_mass;
    cn[0] = m * zg * r * pp + (m * w + ma * w) * q + (-m * v - ma * v) * r;
    cn[1] = (-m * w - ma * w) * pp + m * zg * r * q + (m * u + ma * u) * r;
    cn[2] = (m * (v - zg * pp) + ma * v) * pp + (-m * (u + zg * q) - ma * u) * q;
    cn[3] = -m * zg * r * u + (m * w + ma * w) * v + (-m * (v - zg * pp) - ma * v) * w +
            I * r * q + -I * q * r;
    cn[4] = (-m * w - ma * w) * u + -m * zg * r * v + (m * (u + zg * q) + ma * u) * w +
            -I * r * pp + I * pp * r;
    cn[5] = (m * v + ma * v) * u + (-m * u - ma * u) * v + I * q * pp + -I * pp * q;
}

/* The effort u and the body wrench tau = E F of the thrusters. E's zero pattern:
 * rows 1, 2 and 6 take the horizontal thrusters 1-4, rows 3-5 the vertical 5-8. */
static void thrust_wrench(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                          const double x[ODIN_NX], double effort[8], double tau[6]) {
    double F[8];
    odin_thruster_effort(p, x, in->thrust_cmd, effort);
    odin_delivered_thrust(effort, in->fault, in->efficiency, F);
    for (int i = 0; i < 6; i++) {
        const int first = (i >= 2 && i <= 4) ? 4 : 0;
        const double *row = d->E + i * 8 + first;
        tau[i] = row[0] * F[first] + row[1] * F[first + 1] + row[2] * F[first + 2] +
                 row[3] * F[first + 3];
    }
}

/* dx for a given thruster effort and wrench (see odin_derivatives). */
static int derivatives_with_wrench(const OdinParams *p, const OdinDerived *d,
                                   const OdinInputs *in, const double x[ODIN_NX],
                                   const double effort[8], const double tau[6],
                                   double dx[ODIN_NX]) {
    const double *eta = x, *nu = x + 6;
    double cn[6], D[6], G[6], J1[9], J2[9], rhs[6];
    const Trig t = trig_of(eta);
    if (!isfinite(eta[4]) || !pitch_ok_cos(t.ct)) return ODIN_PITCH_LIMIT;
    rotation_trig(&t, J1);
    euler_rate_trig(&t, J2);
    for (int i = 0; i < 3; i++) {
        dx[i] = J1[i * 3 + 0] * nu[0] + J1[i * 3 + 1] * nu[1] + J1[i * 3 + 2] * nu[2];
        dx[3 + i] = J2[i * 3 + 0] * nu[3] + J2[i * 3 + 1] * nu[4] + J2[i * 3 + 2] * nu[5];
    }
    /* nu_dot = M^-1 (tau - zeta), zeta = C(nu) nu + D(nu) nu + G(eta) */
    coriolis_times_nu(p, d, nu, cn);
    odin_damping_diagonal(p, nu, D);
    restoring_trig(d, &t, G);
    for (int i = 0; i < 6; i++) rhs[i] = tau[i] - (cn[i] + D[i] * nu[i] + G[i]);
    for (int i = 0; i < 6; i++) {
        double a = 0.0;
        for (int j = 0; j < 6; j++) a += d->mass_inv[i * 6 + j] * rhs[j];
        dx[6 + i] = a;
    }
    if (p->thrust_tau > 0.0) {
        for (int i = 0; i < 8; i++) {
            dx[12 + i] = (odin_saturate(in->thrust_cmd[i], p->thrust_max) - effort[i]) /
                         p->thrust_tau;
        }
    } else {
        for (int i = 0; i < 8; i++) dx[12 + i] = 0.0;
    }
    double check = 0.0; /* stays 0 iff every dx[i] is finite (0 * inf is NaN) */
    for (int i = 0; i < ODIN_NX; i++) check += 0.0 * dx[i];
    return check == 0.0 ? ODIN_OK : ODIN_NONFINITE;
}

int odin_derivatives(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     const double x[ODIN_NX], double dx[ODIN_NX]) {
    double effort[8], tau[6];
    thrust_wrench(p, d, in, x, effort, tau);
    return derivatives_with_wrench(p, d, in, x, effort, tau, dx);
}

/* Classical RK4 in the order of operations of ReferencePlant.do_step. Without a
 * lag the thrust depends on the held inputs only, so its wrench is computed once. */
int odin_rk4_substep(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     double x[ODIN_NX], double h, double *bad_theta) {
    const int n = odin_state_count(p);
    const int lag = p->thrust_tau > 0.0;
    double k1[ODIN_NX], k2[ODIN_NX], k3[ODIN_NX], k4[ODIN_NX], xs[ODIN_NX];
    double effort[8], tau[6];
    int status;
    memcpy(xs, x, sizeof(xs));
    thrust_wrench(p, d, in, x, effort, tau);

#define ODIN_STAGE(K, X)                                                  \
    if (lag) thrust_wrench(p, d, in, (X), effort, tau);                   \
    status = derivatives_with_wrench(p, d, in, (X), effort, tau, (K));    \
    if (status != ODIN_OK) {                                              \
        *bad_theta = (X)[4];                                              \
        return status;                                                    \
    }

    ODIN_STAGE(k1, x)
    for (int i = 0; i < n; i++) xs[i] = x[i] + 0.5 * h * k1[i];
    ODIN_STAGE(k2, xs)
    for (int i = 0; i < n; i++) xs[i] = x[i] + 0.5 * h * k2[i];
    ODIN_STAGE(k3, xs)
    for (int i = 0; i < n; i++) xs[i] = x[i] + h * k3[i];
    ODIN_STAGE(k4, xs)
#undef ODIN_STAGE

    for (int i = 0; i < n; i++) {
        xs[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (!isfinite(xs[i])) {
            *bad_theta = xs[4];
            return ODIN_NONFINITE;
        }
    }
    if (!odin_pitch_ok(xs[4])) {
        *bad_theta = xs[4];
        return ODIN_PITCH_LIMIT;
    }
    memcpy(x, xs, n * sizeof(double));
    return ODIN_OK;
}
