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

int odin_derive(const OdinParams *p, OdinDerived *d) {
    /* The same formulas, in the same order of operations, as OdinParameters. */
    d->inertia = 8.0 / 15.0 * ODIN_PI * p->rho_v * pow(p->r, 5.0);
    d->added_mass = 2.0 / 3.0 * ODIN_PI * p->rho * pow(p->r, 3.0);
    d->buoyancy = 4.0 / 3.0 * ODIN_PI * pow(p->r, 3.0) * p->rho * p->g;
    d->net_weight = p->m * p->g - d->buoyancy;
    d->zg_weight = p->zG * p->m * p->g;
    odin_mass_matrix(p, d->inertia, d->added_mass, d->mass);
    odin_thruster_config(p, d->E);
    const int status = odin_invert6(d->mass, d->mass_inv);
    d->valid = (status == ODIN_OK);
    return status;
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

/* G(eta): gravity and buoyancy in the body frame (N, N m). */
void odin_restoring_forces(const OdinDerived *d, const double eta[6], double G[6]) {
    const double wb = d->net_weight, zgw = d->zg_weight;
    const double cf = cos(eta[3]), sf = sin(eta[3]);
    const double ct = cos(eta[4]), st = sin(eta[4]);
    G[0] = wb * st;
    G[1] = -wb * ct * sf;
    G[2] = -wb * ct * cf;
    G[3] = zgw * ct * sf;
    G[4] = zgw * st;
    G[5] = 0.0;
}

/* zeta = C(nu) nu + D(nu) nu + G(eta). */
void odin_nonlinear_forces(const OdinParams *p, const OdinDerived *d, const double eta[6],
                           const double nu[6], double zeta[6]) {
    double C[36], D[6], G[6];
    odin_coriolis_matrix(p, d, nu, C);
    odin_damping_diagonal(p, nu, D);
    odin_restoring_forces(d, eta, G);
    for (int i = 0; i < 6; i++) {
        double cn = 0.0;
        for (int j = 0; j < 6; j++) cn += C[i * 6 + j] * nu[j];
        zeta[i] = cn + D[i] * nu[i] + G[i];
    }
}

int odin_pitch_ok(double theta) {
    return isfinite(theta) && cos(theta) > cos(ODIN_PITCH_LIMIT_RAD);
}

/* J1(phi, theta, psi): body to NED rotation. */
void odin_rotation_matrix(const double eta[6], double J1[9]) {
    const double cf = cos(eta[3]), sf = sin(eta[3]);
    const double ct = cos(eta[4]), st = sin(eta[4]);
    const double cp = cos(eta[5]), sp = sin(eta[5]);
    J1[0] = cp * ct;
    J1[1] = -sp * cf + cp * st * sf;
    J1[2] = sp * sf + cp * cf * st;
    J1[3] = sp * ct;
    J1[4] = cp * cf + sp * st * sf;
    J1[5] = -cp * sf + sp * cf * st;
    J1[6] = -st;
    J1[7] = ct * sf;
    J1[8] = ct * cf;
}

/* J2(phi, theta): body angular velocity to Euler-angle rates. */
int odin_euler_rate_matrix(const double eta[6], double J2[9]) {
    if (!odin_pitch_ok(eta[4])) return ODIN_PITCH_LIMIT;
    const double cf = cos(eta[3]), sf = sin(eta[3]);
    const double ct = cos(eta[4]), tt = tan(eta[4]);
    J2[0] = 1.0;
    J2[1] = sf * tt;
    J2[2] = cf * tt;
    J2[3] = 0.0;
    J2[4] = cf;
    J2[5] = -sf;
    J2[6] = 0.0;
    J2[7] = sf / ct;
    J2[8] = cf / ct;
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
void odin_thruster_effort(const OdinParams *p, const double x[ODIN_NX],
                          const double thrust_cmd[8], double effort[8]) {
    if (p->thrust_tau > 0.0) {
        for (int i = 0; i < 8; i++) effort[i] = x[12 + i];
    } else {
        for (int i = 0; i < 8; i++) effort[i] = odin_saturate(thrust_cmd[i], p->thrust_max);
    }
}

/* efficiency_i * u_i when healthy, exactly 0 in fault modes 1 and 2. */
void odin_delivered_thrust(const double effort[8], const int fault[8],
                           const double efficiency[8], double F[8]) {
    for (int i = 0; i < 8; i++) {
        F[i] = (fault[i] == ODIN_FAULT_HEALTHY) ? efficiency[i] * effort[i] : 0.0;
    }
}

/* I_idle + k_I |u| (healthy or degraded), I_idle (lost propeller),
 * I_stall if u != 0 else I_idle (jammed). */
void odin_motor_current(const OdinParams *p, const double effort[8], const int fault[8],
                        double current[8]) {
    for (int i = 0; i < 8; i++) {
        if (fault[i] == ODIN_FAULT_LOST_PROPELLER) {
            current[i] = p->I_idle;
        } else if (fault[i] == ODIN_FAULT_JAMMED) {
            current[i] = (effort[i] != 0.0) ? p->I_stall : p->I_idle;
        } else {
            current[i] = p->I_idle + p->k_I * fabs(effort[i]);
        }
    }
}

int odin_derivatives(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     const double x[ODIN_NX], double dx[ODIN_NX]) {
    const double *eta = x, *nu = x + 6;
    double effort[8], F[8], tau[6], zeta[6], J1[9], J2[9], rhs[6];
    if (!odin_pitch_ok(eta[4])) return ODIN_PITCH_LIMIT;
    odin_thruster_effort(p, x, in->thrust_cmd, effort);
    odin_delivered_thrust(effort, in->fault, in->efficiency, F);
    for (int i = 0; i < 6; i++) {
        double t = 0.0;
        for (int j = 0; j < 8; j++) t += d->E[i * 8 + j] * F[j];
        tau[i] = t;
    }
    odin_rotation_matrix(eta, J1);
    (void)odin_euler_rate_matrix(eta, J2); /* pitch checked above */
    for (int i = 0; i < 3; i++) {
        dx[i] = J1[i * 3 + 0] * nu[0] + J1[i * 3 + 1] * nu[1] + J1[i * 3 + 2] * nu[2];
        dx[3 + i] = J2[i * 3 + 0] * nu[3] + J2[i * 3 + 1] * nu[4] + J2[i * 3 + 2] * nu[5];
    }
    odin_nonlinear_forces(p, d, eta, nu, zeta);
    for (int i = 0; i < 6; i++) rhs[i] = tau[i] - zeta[i];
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
    for (int i = 0; i < ODIN_NX; i++) {
        if (!isfinite(dx[i])) return ODIN_NONFINITE;
    }
    return ODIN_OK;
}

/* Classical RK4 in the order of operations of ReferencePlant.do_step. */
int odin_rk4_substep(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     double x[ODIN_NX], double h, double *bad_theta) {
    const int n = odin_state_count(p);
    double k1[ODIN_NX], k2[ODIN_NX], k3[ODIN_NX], k4[ODIN_NX], xs[ODIN_NX];
    int status;
    memcpy(xs, x, sizeof(xs));

#define ODIN_STAGE(K, X)                               \
    status = odin_derivatives(p, d, in, (X), (K));     \
    if (status != ODIN_OK) {                           \
        *bad_theta = (X)[4];                           \
        return status;                                 \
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
