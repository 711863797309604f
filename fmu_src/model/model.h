/* Fossen's generic 6-DOF vehicle model (SPEC sec. 8; for ODIN exactly SPEC sec. 2),
 * in an ocean current (SPEC sec. 9), as plain C functions on arrays. Nothing here
 * knows about FMI.
 *
 * Conventions: eta = [x, y, z, phi, theta, psi] (NED m, rad), nu = [u, v, w,
 * p, q, r] (body m/s, rad/s). Matrices are row-major: A[i*ncols + j].
 * The state vector is x = [eta (6), nu (6), thrust_lag (n)] (MODEL_NX);
 * the lag entries are the thruster efforts u_i (N); they are integrated when
 * some tau[i] > 0, and stay constant for the thrusters with tau[i] == 0.
 */
#ifndef ODIN_MODEL_H
#define ODIN_MODEL_H

#include "config.h"

/* Status codes of the model functions */
#define ODIN_OK 0
#define ODIN_PITCH_LIMIT 1     /* cos(theta) <= cos(ODIN_PITCH_LIMIT_RAD), or theta not finite */
#define ODIN_NONFINITE 2       /* a derivative or a new state is inf/NaN */
#define ODIN_SINGULAR_MASS 3   /* the mass matrix is not symmetric positive definite */

/* The physical parameters of the generic model (SI, body frame about CO), in the
 * order of their value references (config.h, ODIN_PARAMETER_BLOCKS): doubles only,
 * so that entry k of the parameters is ((double *)p)[k]. Matrices are row-major. */
typedef struct {
    double m;                                      /* kg */
    double r_G[3];                                 /* m: centre of gravity */
    double I_O[9];                                 /* kg m^2: inertia about CO */
    double V;                                      /* m^3: displaced volume */
    double r_B[3];                                 /* m: centre of buoyancy */
    double rho, g;                                 /* kg/m^3, m/s^2 */
    double M_A[36];                                /* added mass */
    double D_lin[6], D_quad[6];                    /* damping: D_lin + D_quad |nu| */
    double position[ODIN_N_THRUSTERS][3];          /* m: r_i */
    double direction[ODIN_N_THRUSTERS][3];         /* unit d_i */
    double max_forward[ODIN_N_THRUSTERS];          /* N */
    double max_reverse[ODIN_N_THRUSTERS];          /* N (a positive number) */
    double deadband[ODIN_N_THRUSTERS];             /* N */
    double tau[ODIN_N_THRUSTERS];                  /* s: lag time constant, 0 ideal */
    double I_idle[ODIN_N_THRUSTERS];               /* A */
    double k_I[ODIN_N_THRUSTERS];                  /* A/N */
    double I_stall[ODIN_N_THRUSTERS];              /* A */
} OdinParams;

/* Quantities derived from the parameters once (odin_derive). */
typedef struct {
    double net_weight;     /* W - B = m g - rho g V (N) */
    double arm[3];         /* r_G W - r_B B (N m) */
    double rigid_mass[36]; /* M_RB */
    double mass[36];       /* M = M_RB + M_A */
    double mass_inv[36];   /* M^-1 */
    double E[6 * ODIN_N_THRUSTERS];  /* thruster configuration matrix, column i [d_i; r_i x d_i] */
    int lag;               /* 1 when some tau[i] > 0 */
    int valid;             /* 1 when M is symmetric positive definite and mass_inv holds M^-1 */
} OdinDerived;

/* The inputs held over a step. */
typedef struct {
    const double *thrust_cmd;   /* [n] commanded forces (N); with thruster curves
                                   (ODIN_HAS_CURVES) the ESC commands command[n], in the
                                   units of each curve's command column */
    const int *fault;           /* [n] 0 healthy, 1 lost propeller, 2 jammed */
    const double *efficiency;   /* [n] in [0, 1] */
    const double *current_ned;  /* [3] ocean current velocity v_c, NED frame (m/s) */
#ifdef ODIN_HAS_CURVES
    const double *target;       /* [n] thrust_scale * curve_i(command_i) (N): what each
                                   held command settles to, worked out when it is set
                                   (odin_curve_target), not at every evaluation */
    const double *table_current; /* [n] curve_i's current at command_i (A), likewise */
#endif
} OdinInputs;

void odin_default_params(OdinParams *p);

/* Derived quantities; returns ODIN_SINGULAR_MASS unless M is symmetric positive definite. */
int odin_derive(const OdinParams *p, OdinDerived *d);

/* Matrices and forces of Eq. 1 */
void odin_thruster_config(const OdinParams *p, double E[6 * ODIN_N_THRUSTERS]);
void odin_rigid_body_mass_matrix(const OdinParams *p, double M_RB[36]);
void odin_mass_matrix(const OdinParams *p, double M[36]);
int odin_invert6(const double A[36], double A_inv[36]);
void odin_damping_diagonal(const OdinParams *p, const double nu[6], double D[6]);
void odin_restoring_forces(const OdinDerived *d, const double eta[6], double G[6]);
/* zeta = C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + G(eta), nu_r = nu - [J1^T v_c; 0],
 * with v_c = current_ned (m/s, NED); v_c = 0 gives C(nu) nu + D(nu) nu + G(eta). */
void odin_nonlinear_forces(const OdinParams *p, const OdinDerived *d, const double eta[6],
                           const double nu[6], const double current_ned[3], double zeta[6]);

/* Kinematics of Eq. 2 and 5 */
int odin_pitch_ok(double theta);
void odin_rotation_matrix(const double eta[6], double J1[9]);
int odin_euler_rate_matrix(const double eta[6], double J2[9]);

/* Thruster model (SPEC sec. 2, 8 and 10); i is 0-based */
double odin_saturate(const OdinParams *p, int i, double cmd);
int odin_state_count(const OdinDerived *d);  /* MODEL_NX with a lag, else 12 */
/* Thruster i: the thrust its held input settles to (N): the saturated command of an
 * ideal thruster, thrust_scale * curve(command) with curves (see model.c). */
double odin_target_of(const OdinParams *p, const OdinInputs *in, int i);
/* Thruster i: effort u_i (N), delivered force (N), motor current (A). */
double odin_effort_of(const OdinParams *p, const OdinInputs *in, const double x[MODEL_NX],
                      int i);
double odin_thruster_force(double effort, int fault, double efficiency);
double odin_thruster_current(const OdinParams *p, const OdinInputs *in, int i, double effort);
#ifdef ODIN_HAS_CURVES
/* Thruster i's slew limit (N/s; 0: none), a constant of the vehicle (config.h). */
double odin_slew(int i);
/* thrust_scale * curve_i(command) (N): the thrust thruster i's held command settles to. */
double odin_curve_target(double thrust_scale, int i, double command);
/* curve_i's current at command (A), before the fault modes of odin_thruster_current. */
double odin_curve_current(int i, double command);
#endif

/* dx/dt of the full state; a lag derivative is 0 when its tau[i] == 0.
 * Returns ODIN_OK, ODIN_PITCH_LIMIT or ODIN_NONFINITE (dx is then unspecified). */
int odin_derivatives(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     const double x[MODEL_NX], double dx[MODEL_NX]);

/* One classical RK4 step of length h (s) on the odin_state_count(d) states.
 * x is updated only on success; on failure *bad_theta holds the pitch (rad) of
 * the stage that failed. */
int odin_rk4_substep(const OdinParams *p, const OdinDerived *d, const OdinInputs *in,
                     double x[MODEL_NX], double h, double *bad_theta);

#endif /* ODIN_MODEL_H */
