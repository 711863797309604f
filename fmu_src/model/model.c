/* Fossen's generic vehicle model: the math of SPEC sec. 8 and 9 on plain arrays (see model.h).
 *
 * Ocean current (SPEC sec. 9): with v_c the current in NED (m/s, held over a step)
 * and nu_r = nu - [J1(eta)^T v_c; 0] the velocity relative to the water,
 *
 *     M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau,
 *
 * M = M_RB + M_A multiplying nu_dot. This is the reading of SPEC sec. 9, which names
 * C_A and D only. Fossen's relative-velocity model (Handbook sec. 8.3, as SPEC sec. 9
 * cites it) writes M_RB nu_dot + M_A nu_r_dot; for a current constant in NED,
 * nu_r_dot - nu_dot = [S(omega) J1^T v_c; 0], so the two differ by
 * M_A [S(omega) J1^T v_c; 0] while the vehicle turns in a current: that term is not
 * modelled. With v_c = 0 (all three exactly 0) the arithmetic is that of the model
 * without a current, bit for bit.
 *
 * Measured thruster curves (SPEC sec. 10): a vehicle whose thrusters all carry a curve
 * is rendered with ODIN_HAS_CURVES and its tables as constants in config.h (the FMU is
 * generated per vehicle; its instantiation token covers the tables). Its inputs
 * command[i] (held in OdinInputs.thrust_cmd) are ESC commands in the units of each
 * curve's command column, and thruster i
 *   - settles to the thrust T_i = thrust_scale * curve_i(command_i) (N): linear
 *     interpolation between rows, exactly the row's thrust at a row, exactly 0 inside
 *     the deadband, and a command outside the table clipped to its ends;
 *   - with tau_i > 0, follows it through the lag, whose rate is limited by the slew
 *     limit: du_i/dt = clamp((T_i - u_i) / tau_i, -slew_i, +slew_i) (N/s; slew_i = 0 is
 *     no limit). The slew limit is thus a bound on the rate of the delivered thrust that
 *     acts on the lag: a step of the target moves the thrust at the slew rate until the
 *     lag's own rate (T_i - u_i) / tau_i falls below it, then exponentially. The clamp
 *     keeps the right-hand side continuous (Lipschitz), so Model Exchange integrates it
 *     as it is, and Co-Simulation integrates the same vector field with its RK4, so the
 *     two agree to the integrators' accuracy. A slew limit on a thruster without a lag
 *     (tau_i = 0) is refused when leaving Initialization Mode (variables.c): the rate of
 *     an instantaneous thrust cannot be bounded without a state;
 *   - with tau_i = 0, delivers u_i = T_i at once;
 *   - delivers efficiency_i * u_i when healthy, 0 in fault modes 1 and 2 (as ideal ones);
 *   - draws the curve's current at its command (replacing I_idle + k_I |u|); with a lost
 *     propeller lost_current_fraction_i times that; jammed, I_stall_i while its command
 *     lies outside the deadband (curve_i(command_i) != 0, the ESC drives the motor), the
 *     table's current (0 for a T200) inside it. The current does not depend on
 *     thrust_scale or efficiency. */
#include "model.h"

#include <string.h>
#include <math.h>

#ifdef ODIN_HAS_CURVES
#include "thruster_curve.h"

/* Thruster i's rows are entries CURVE_FIRST[i] .. CURVE_FIRST[i] + CURVE_ROWS[i] - 1. */
static const double CURVE_COMMAND[ODIN_CURVE_TOTAL_ROWS] = ODIN_CURVE_COMMAND;
static const double CURVE_THRUST[ODIN_CURVE_TOTAL_ROWS] = ODIN_CURVE_THRUST;
static const double CURVE_CURRENT[ODIN_CURVE_TOTAL_ROWS] = ODIN_CURVE_CURRENT;
static const int CURVE_FIRST[ODIN_N_THRUSTERS] = ODIN_CURVE_FIRST;
static const int CURVE_ROWS[ODIN_N_THRUSTERS] = ODIN_CURVE_ROWS;
static const double SLEW[ODIN_N_THRUSTERS] = ODIN_SLEW;
static const double LOST_CURRENT_FRACTION[ODIN_N_THRUSTERS] = ODIN_LOST_CURRENT_FRACTION;

double odin_slew(int i) {
    return SLEW[i];
}


/* Thruster i's curve thrust (N) at command, not scaled. */
static double curve_thrust_of(int i, double command) {
    const int k = CURVE_FIRST[i];
    return curve_thrust(CURVE_COMMAND + k, CURVE_THRUST + k, CURVE_ROWS[i], command);
}

double odin_curve_target(double thrust_scale, int i, double command) {
    return thrust_scale * curve_thrust_of(i, command);
}

double odin_curve_current(int i, double command) {
    const int k = CURVE_FIRST[i];
    return curve_current(CURVE_COMMAND + k, CURVE_CURRENT + k, CURVE_ROWS[i], command);
}
#endif

/* OdinParams holds doubles only, in VR order (variables.c indexes it as an array). */
typedef char odin_params_are_packed[(sizeof(OdinParams) == ODIN_N_PARAMS * sizeof(double)) ? 1
                                                                                             : -1];

void odin_default_params(OdinParams *p) {
    static const double defaults[ODIN_N_PARAMS] = DEFAULT_PARAMS;
    memcpy(p, defaults, sizeof(defaults));
}

/* E (6xn): column i is [d_i; r_i x d_i]. */
void odin_thruster_config(const OdinParams *p, double E[6 * ODIN_N_THRUSTERS]) {
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
        const double *r = p->position[i], *d = p->direction[i];
        E[0 * ODIN_N_THRUSTERS + i] = d[0];
        E[1 * ODIN_N_THRUSTERS + i] = d[1];
        E[2 * ODIN_N_THRUSTERS + i] = d[2];
        E[3 * ODIN_N_THRUSTERS + i] = r[1] * d[2] - r[2] * d[1];
        E[4 * ODIN_N_THRUSTERS + i] = r[2] * d[0] - r[0] * d[2];
        E[5 * ODIN_N_THRUSTERS + i] = r[0] * d[1] - r[1] * d[0];
    }
}

/* M_RB = [[m I3, -m S(r_G)], [m S(r_G), I_O]]. */
void odin_rigid_body_mass_matrix(const OdinParams *p, double rb[36]) {
    const double m = p->m;
    const double x = m * p->r_G[0], y = m * p->r_G[1], z = m * p->r_G[2];
    const double S[9] = {0.0, -z, y, z, 0.0, -x, -y, x, 0.0}; /* m S(r_G) */
    memset(rb, 0, 36 * sizeof(double));
    for (int i = 0; i < 3; i++) {
        rb[i * 6 + i] = m;
        for (int j = 0; j < 3; j++) {
            rb[i * 6 + 3 + j] = -S[i * 3 + j];
            rb[(3 + i) * 6 + j] = S[i * 3 + j];
            rb[(3 + i) * 6 + 3 + j] = p->I_O[i * 3 + j];
        }
    }
}

/* M = M_RB + M_A. */
void odin_mass_matrix(const OdinParams *p, double M[36]) {
    double rb[36];
    odin_rigid_body_mass_matrix(p, rb);
    for (int k = 0; k < 36; k++) M[k] = rb[k] + p->M_A[k];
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

static int symmetric6(const double A[36]) {
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < i; j++) {
            if (A[i * 6 + j] != A[j * 6 + i]) return 0;
        }
    }
    return 1;
}

int odin_derive(const OdinParams *p, OdinDerived *d) {
    /* The order of operations of ftc_component.vehicle (W = m g, B = V rho g). */
    const double weight = p->m * p->g;
    const double buoyancy = p->V * p->rho * p->g;
    d->net_weight = weight - buoyancy;
    for (int k = 0; k < 3; k++) d->arm[k] = p->r_G[k] * weight - p->r_B[k] * buoyancy;
    odin_rigid_body_mass_matrix(p, d->rigid_mass);
    odin_mass_matrix(p, d->mass);
    odin_thruster_config(p, d->E);
    d->lag = 0;
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
        if (p->tau[i] > 0.0) d->lag = 1;
    }
    int status = odin_invert6(d->mass, d->mass_inv);
    if (status == ODIN_OK && !(symmetric6(d->mass) && positive_definite6(d->mass)))
        status = ODIN_SINGULAR_MASS;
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

/* J1: the body-to-NED rotation. */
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

/* D(nu) = diag(D_lin + D_quad |nu|). */
void odin_damping_diagonal(const OdinParams *p, const double nu[6], double D[6]) {
    for (int i = 0; i < 6; i++) D[i] = p->D_quad[i] * fabs(nu[i]) + p->D_lin[i];
}

/* Fossen's restoring vector: W at r_G, B at r_B (Fossen 2011, eq. 4.6). */
static void restoring_trig(const OdinDerived *d, const Trig *t, double G[6]) {
    const double net = d->net_weight;
    const double ax = d->arm[0], ay = d->arm[1], az = d->arm[2];
    G[0] = net * t->st;
    G[1] = -net * t->ct * t->sf;
    G[2] = -net * t->ct * t->cf;
    G[3] = -ay * t->ct * t->cf + az * t->ct * t->sf;
    G[4] = az * t->st + ax * t->ct * t->cf;
    G[5] = -ax * t->ct * t->sf - ay * t->st;
}

/* G(eta): gravity and buoyancy in the body frame (N, N m). */
void odin_restoring_forces(const OdinDerived *d, const double eta[6], double G[6]) {
    const Trig t = trig_of(eta);
    restoring_trig(d, &t, G);
}

/* C(v) v, C(v) Kirchhoff's form of the symmetric 6x6 mass matrix A:
 * with (a; b) = A v, C(v) v = [v2 x a; v1 x a + v2 x b]. */
static void kirchhoff_times(const double A[36], const double nu[6], double cn[6]) {
    double mom[6];
    for (int i = 0; i < 6; i++) {
        const double *row = A + i * 6;
        mom[i] = row[0] * nu[0] + row[1] * nu[1] + row[2] * nu[2] + row[3] * nu[3] +
                 row[4] * nu[4] + row[5] * nu[5];
    }
    const double *a = mom, *b = mom + 3, *n1 = nu, *n2 = nu + 3;
    cn[0] = n2[1] * a[2] - n2[2] * a[1];
    cn[1] = n2[2] * a[0] - n2[0] * a[2];
    cn[2] = n2[0] * a[1] - n2[1] * a[0];
    cn[3] = (n1[1] * a[2] - n1[2] * a[1]) + (n2[1] * b[2] - n2[2] * b[1]);
    cn[4] = (n1[2] * a[0] - n1[0] * a[2]) + (n2[2] * b[0] - n2[0] * b[2]);
    cn[5] = (n1[0] * a[1] - n1[1] * a[0]) + (n2[0] * b[1] - n2[1] * b[0]);
}

/* 1 when the current is exactly zero: the model without a current applies, bit for bit. */
static int no_current(const double v_c[3]) {
    return v_c[0] == 0.0 && v_c[1] == 0.0 && v_c[2] == 0.0;
}

/* zeta = C(nu) nu + D(nu) nu + G(eta), C(nu) nu by one Kirchhoff product of
 * M = M_RB + M_A (linear in M, so C_RB + C_A). */
static void nonlinear_trig(const OdinParams *p, const OdinDerived *d, const Trig *t,
                           const double nu[6], double zeta[6]) {
    double cn[6], D[6], G[6];
    kirchhoff_times(d->mass, nu, cn);
    odin_damping_diagonal(p, nu, D);
    restoring_trig(d, t, G);
    for (int i = 0; i < 6; i++) zeta[i] = cn[i] + D[i] * nu[i] + G[i];
}

/* In the current v_c (NED): zeta = C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + G(eta),
 * nu_r = nu - [J1^T v_c; 0], J1 the body-to-NED rotation at eta (see the top of the file). */
static void nonlinear_current_trig(const OdinParams *p, const OdinDerived *d, const Trig *t,
                                   const double J1[9], const double nu[6],
                                   const double v_c[3], double zeta[6]) {
    double nu_r[6], c_rb[6], c_a[6], D[6], G[6];
    for (int i = 0; i < 3; i++) {
        nu_r[i] = nu[i] - (J1[0 * 3 + i] * v_c[0] + J1[1 * 3 + i] * v_c[1] +
                           J1[2 * 3 + i] * v_c[2]);
        nu_r[3 + i] = nu[3 + i];
    }
    kirchhoff_times(d->rigid_mass, nu, c_rb);
    kirchhoff_times(p->M_A, nu_r, c_a);
    odin_damping_diagonal(p, nu_r, D);
    restoring_trig(d, t, G);
    for (int i = 0; i < 6; i++) zeta[i] = c_rb[i] + c_a[i] + D[i] * nu_r[i] + G[i];
}

/* zeta for the current v_c: without one (v_c = 0) by nonlinear_trig. */
static void nonlinear_in_current(const OdinParams *p, const OdinDerived *d, const Trig *t,
                                 const double J1[9], const double nu[6], const double v_c[3],
                                 double zeta[6]) {
    if (no_current(v_c)) {
        nonlinear_trig(p, d, t, nu, zeta);
    } else {
        nonlinear_current_trig(p, d, t, J1, nu, v_c, zeta);
    }
}

void odin_nonlinear_forces(const OdinParams *p, const OdinDerived *d, const double eta[6],
                           const double nu[6], const double current_ned[3], double zeta[6]) {
    const Trig t = trig_of(eta);
    double J1[9];
    rotation_trig(&t, J1);
    nonlinear_in_current(p, d, &t, J1, nu, current_ned, zeta);
}

/* cos(theta) > cos(limit); false for a non-finite theta (cos gives NaN). */
static int pitch_ok_cos(double cos_theta) {
    return cos_theta > cos(ODIN_PITCH_LIMIT_RAD); /* folded at compile time */
}

int odin_pitch_ok(double theta) {
    return isfinite(theta) && pitch_ok_cos(cos(theta));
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

/* Thruster i's command after its deadband and its forward/reverse limits. */
double odin_saturate(const OdinParams *p, int i, double cmd) {
    if (fabs(cmd) < p->deadband[i]) return 0.0;
    if (cmd > p->max_forward[i]) return p->max_forward[i];
    if (cmd < -p->max_reverse[i]) return -p->max_reverse[i];
    return cmd;
}

int odin_state_count(const OdinDerived *d) {
    return d->lag ? MODEL_NX : MODEL_NX_NO_LAG;
}

/* The thrust thruster i's held input settles to (N): see the top of the file. */
double odin_target_of(const OdinParams *p, const OdinInputs *in, int i) {
#ifdef ODIN_HAS_CURVES
    (void)p;
    return in->target[i]; /* odin_curve_target of the held command */
#else
    return odin_saturate(p, i, in->thrust_cmd[i]);
#endif
}

/* u_i: the lag state when tau[i] > 0, else the target. */
double odin_effort_of(const OdinParams *p, const OdinInputs *in, const double x[MODEL_NX],
                      int i) {
    return p->tau[i] > 0.0 ? x[12 + i] : odin_target_of(p, in, i);
}

/* efficiency_i * u_i when healthy, exactly 0 in fault modes 1 and 2. */
double odin_thruster_force(double effort, int fault, double efficiency) {
    return (fault == ODIN_FAULT_HEALTHY) ? efficiency * effort : 0.0;
}

#ifdef ODIN_HAS_CURVES
/* The curve's current at the command; lost propeller: lost_current_fraction of it;
 * jammed: I_stall outside the deadband, the table's current inside it. */
double odin_thruster_current(const OdinParams *p, const OdinInputs *in, int i, double effort) {
    (void)effort;
    const double table = in->table_current[i]; /* odin_curve_current of the held command */
    const int fault = in->fault[i];
    if (fault == ODIN_FAULT_LOST_PROPELLER) return LOST_CURRENT_FRACTION[i] * table;
    if (fault == ODIN_FAULT_JAMMED)
        return (curve_thrust_of(i, in->thrust_cmd[i]) != 0.0) ? p->I_stall[i] : table;
    return table;
}
#else
/* I_idle + k_I |u| (healthy or degraded), I_idle (lost propeller),
 * I_stall if u != 0 else I_idle (jammed). */
double odin_thruster_current(const OdinParams *p, const OdinInputs *in, int i, double effort) {
    const int fault = in->fault[i];
    if (fault == ODIN_FAULT_LOST_PROPELLER) return p->I_idle[i];
    if (fault == ODIN_FAULT_JAMMED) return (effort != 0.0) ? p->I_stall[i] : p->I_idle[i];
    return p->I_idle[i] + p->k_I[i] * fabs(effort);
}
#endif

/* d u_i / dt of a thruster with a lag (tau[i] > 0): (target - u) / tau, clamped to the
 * slew limit with curves. */
static double lag_rate(const OdinParams *p, const OdinInputs *in, int i, double effort) {
    double rate = (odin_target_of(p, in, i) - effort) / p->tau[i];
#ifdef ODIN_HAS_CURVES
    const double slew = SLEW[i];
    if (slew > 0.0) {
        if (rate > slew) {
            rate = slew;
        } else if (rate < -slew) {
            rate = -slew;
        }
    }
#endif
    return rate;
}

/* The effort u and the body wrench tau = E F of the thrusters. */
static void thrust_wrench(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                          const double x[MODEL_NX], double effort[ODIN_N_THRUSTERS],
                          double tau[6]) {
    double F[ODIN_N_THRUSTERS];
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
        effort[i] = odin_effort_of(p, in, x, i);
        F[i] = odin_thruster_force(effort[i], in->fault[i], in->efficiency[i]);
    }
    for (int k = 0; k < 6; k++) {
        const double *row = d->E + k * ODIN_N_THRUSTERS;
        double s = 0.0;
        for (int i = 0; i < ODIN_N_THRUSTERS; i++) s += row[i] * F[i];
        tau[k] = s;
    }
}

/* dx for a given thruster effort and wrench (see odin_derivatives). */
static int derivatives_with_wrench(const OdinParams *p, const OdinDerived *d,
                                   const OdinInputs *in, const double x[MODEL_NX],
                                   const double effort[ODIN_N_THRUSTERS], const double tau[6],
                                   double dx[MODEL_NX]) {
    const double *eta = x, *nu = x + 6;
    double zeta[6], J1[9], J2[9], rhs[6];
    const Trig t = trig_of(eta);
    if (!isfinite(eta[4]) || !pitch_ok_cos(t.ct)) return ODIN_PITCH_LIMIT;
    rotation_trig(&t, J1);
    euler_rate_trig(&t, J2);
    for (int i = 0; i < 3; i++) {
        dx[i] = J1[i * 3 + 0] * nu[0] + J1[i * 3 + 1] * nu[1] + J1[i * 3 + 2] * nu[2];
        dx[3 + i] = J2[i * 3 + 0] * nu[3] + J2[i * 3 + 1] * nu[4] + J2[i * 3 + 2] * nu[5];
    }
    /* nu_dot = M^-1 (tau - zeta), zeta = C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + G(eta) */
    nonlinear_in_current(p, d, &t, J1, nu, in->current_ned, zeta);
    for (int i = 0; i < 6; i++) rhs[i] = tau[i] - zeta[i];
    for (int i = 0; i < 6; i++) {
        double a = 0.0;
        for (int j = 0; j < 6; j++) a += d->mass_inv[i * 6 + j] * rhs[j];
        dx[6 + i] = a;
    }
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
        dx[12 + i] = p->tau[i] > 0.0 ? lag_rate(p, in, i, effort[i]) : 0.0;
    }
    double check = 0.0; /* stays 0 iff every dx[i] is finite (0 * inf is NaN) */
    for (int i = 0; i < MODEL_NX; i++) check += 0.0 * dx[i];
    return check == 0.0 ? ODIN_OK : ODIN_NONFINITE;
}

int odin_derivatives(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     const double x[MODEL_NX], double dx[MODEL_NX]) {
    double effort[ODIN_N_THRUSTERS], tau[6];
    thrust_wrench(p, d, in, x, effort, tau);
    return derivatives_with_wrench(p, d, in, x, effort, tau, dx);
}

/* Classical RK4 in the order of operations of ReferencePlant.do_step. Without a
 * lag the thrust depends on the held inputs only, so its wrench is computed once. */
int odin_rk4_substep(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     double x[MODEL_NX], double h, double *bad_theta) {
    const int n = odin_state_count(d);
    const int lag = d->lag;
    double k1[MODEL_NX], k2[MODEL_NX], k3[MODEL_NX], k4[MODEL_NX], xs[MODEL_NX];
    double effort[ODIN_N_THRUSTERS], tau[6];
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
