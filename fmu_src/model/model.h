/* ODIN AUV model (Podder & Sarkar 2001, Eq. 1-5 and 17; SPEC sec. 2) as plain
 * C functions on arrays. Nothing here knows about FMI.
 *
 * Conventions: eta = [x, y, z, phi, theta, psi] (NED m, rad), nu = [u, v, w,
 * p, q, r] (body m/s, rad/s). Matrices are row-major: A[i*ncols + j].
 * The state vector is x = [eta (6), nu (6), thrust_lag (8)] (ODIN_NX = 20);
 * the lag entries are the thruster efforts u_i (N) and are only integrated
 * when thrust_tau > 0.
 */
#ifndef ODIN_MODEL_H
#define ODIN_MODEL_H

#include "config.h"

/* Status codes of the model functions */
#define ODIN_OK 0
#define ODIN_PITCH_LIMIT 1     /* cos(theta) <= cos(ODIN_PITCH_LIMIT_RAD), or theta not finite */
#define ODIN_NONFINITE 2       /* a derivative or a new state is inf/NaN */
#define ODIN_SINGULAR_MASS 3   /* the mass matrix is not symmetric positive definite */

/* The physical parameters, the fields of ftc_component.parameters.OdinParameters (SI). */
typedef struct {
    double r, m, zG, rho, rho_v, g;   /* m, kg, m, kg/m^3, kg/m^3, m/s^2 */
    double dt1, dt2, d1, d2;          /* N s^2/m^2, N s/m, N m s^2, N m s */
    double R, Rz;                     /* m: vertical / horizontal thruster lever arms */
    double thrust_max, thrust_tau;    /* N, s */
    double I_idle, k_I, I_stall;      /* A, A/N, A */
} OdinParams;

/* Quantities derived from the parameters once (odin_derive). */
typedef struct {
    double inertia;        /* Ixx = Iyy = Izz = (8/15) pi rho_v r^5 (kg m^2) */
    double added_mass;     /* m_a = (2/3) pi rho r^3 (kg) */
    double buoyancy;       /* B_f = (4/3) pi r^3 rho g (N) */
    double net_weight;     /* m g - B_f (N) */
    double zg_weight;      /* zG m g (N m) */
    double mass[36];       /* M = M_RB + M_A */
    double mass_inv[36];   /* M^-1 */
    double E[48];          /* thruster configuration matrix, 6x8 */
    int valid;             /* 1 when M is positive definite and mass_inv holds M^-1 */
} OdinDerived;

/* The inputs held over a step. */
typedef struct {
    const double *thrust_cmd;   /* [8] commanded forces (N) */
    const int *fault;           /* [8] 0 healthy, 1 lost propeller, 2 jammed */
    const double *efficiency;   /* [8] in [0, 1] */
} OdinInputs;

void odin_default_params(OdinParams *p);

/* Derived quantities; returns ODIN_SINGULAR_MASS unless M is positive definite. */
int odin_derive(const OdinParams *p, OdinDerived *d);

/* Matrices and forces of Eq. 1 */
void odin_thruster_config(const OdinParams *p, double E[48]);
void odin_mass_matrix(const OdinParams *p, double inertia, double added_mass, double M[36]);
int odin_invert6(const double A[36], double A_inv[36]);
void odin_coriolis_matrix(const OdinParams *p, const OdinDerived *d, const double nu[6],
                          double C[36]);
void odin_damping_diagonal(const OdinParams *p, const double nu[6], double D[6]);
void odin_restoring_forces(const OdinDerived *d, const double eta[6], double G[6]);
void odin_nonlinear_forces(const OdinParams *p, const OdinDerived *d, const double eta[6],
                           const double nu[6], double zeta[6]);

/* Kinematics of Eq. 2 and 5 */
int odin_pitch_ok(double theta);
void odin_rotation_matrix(const double eta[6], double J1[9]);
int odin_euler_rate_matrix(const double eta[6], double J2[9]);

/* Thruster model (SPEC sec. 2) */
double odin_saturate(double cmd, double thrust_max);
int odin_state_count(const OdinParams *p);  /* 20 with a lag, else 12 */
/* Thruster i (0-based): effort u_i (N), delivered force (N), motor current (A). */
double odin_effort_of(const OdinParams *p, const double x[ODIN_NX], const double thrust_cmd[8],
                      int i);
double odin_thruster_force(double effort, int fault, double efficiency);
double odin_thruster_current(const OdinParams *p, double effort, int fault);
/* The same for all eight thrusters. */
void odin_thruster_effort(const OdinParams *p, const double x[ODIN_NX],
                          const double thrust_cmd[8], double effort[8]);
void odin_delivered_thrust(const double effort[8], const int fault[8],
                           const double efficiency[8], double F[8]);
void odin_motor_current(const OdinParams *p, const double effort[8], const int fault[8],
                        double current[8]);

/* dx/dt of the full state; the lag derivatives are 0 when thrust_tau == 0.
 * Returns ODIN_OK, ODIN_PITCH_LIMIT or ODIN_NONFINITE (dx is then unspecified). */
int odin_derivatives(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     const double x[ODIN_NX], double dx[ODIN_NX]);

/* One classical RK4 step of length h (s) on the odin_state_count() states.
 * x is updated only on success; on failure *bad_theta holds the pitch (rad) of
 * the stage that failed. */
int odin_rk4_substep(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     double x[ODIN_NX], double h, double *bad_theta);

#endif /* ODIN_MODEL_H */
