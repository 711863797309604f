/* The ODIN model instance behind the FMI layer: its data, its variables by
 * value reference, their validation, states, derivatives and one substep.
 *
 * This is the only model-specific file the FMI layer (fmu.c, fmi2.c, fmi3.c)
 * calls. It knows nothing of FMI types; it reports MODEL_OK, MODEL_DISCARD or
 * MODEL_ERROR and writes a human-readable reason into msg.
 */
#ifndef ODIN_VARIABLES_H
#define ODIN_VARIABLES_H

#include <stddef.h>

#include "config.h"
#include "model.h"

#define MODEL_OK 0
#define MODEL_DISCARD 2
#define MODEL_ERROR 3

/* What a value reference is, for the state machine of the FMI layer. */
typedef enum {
    VAR_NONE = 0,          /* not a value reference of this model */
    VAR_INDEPENDENT,       /* time (FMI 3.0 only) */
    VAR_PARAMETER,         /* causality parameter, variability fixed */
    VAR_INPUT_CONTINUOUS,  /* thrust_cmd (command with curves), efficiency, current_ned */
    VAR_INPUT_DISCRETE,    /* fault */
    VAR_OUTPUT,            /* eta, nu, thrust, current */
    VAR_LOCAL              /* derivatives and the lag states */
} VarKind;

typedef enum { VT_NONE = 0, VT_REAL, VT_INTEGER } VarType;

typedef struct {
    OdinParams p;
    OdinDerived d;
    double internal_step;              /* s */
    double eta0[ODIN_N_DOF], nu0[ODIN_N_DOF];
    double thrust_cmd[ODIN_N_THRUSTERS];   /* thrust_cmd (N), or command with curves */
    double efficiency[ODIN_N_THRUSTERS];
    int fault[ODIN_N_THRUSTERS];
    double current_ned[ODIN_N_CURRENT_AXES];  /* ocean current, NED (m/s) */
    double x[MODEL_NX];                 /* eta, nu, thrust_lag */
#ifdef ODIN_HAS_CURVES
    double thrust_scale;                /* parameter: factor (> 0) on every curve's thrust */
    double target[ODIN_N_THRUSTERS];    /* odin_curve_target of each command, kept by the
                                           setters of command[i] and thrust_scale */
    double table_current[ODIN_N_THRUSTERS]; /* odin_curve_current of each command */
#endif
} ModelData;

VarKind model_var_kind(unsigned vr);
VarType model_var_type(unsigned vr);
/* Writes the variable's name (e.g. "thrust_cmd[3]") into buf. */
void model_var_name(unsigned vr, char *buf, size_t n);

/* Start values of every variable; the state is eta0, nu0 and zero lag. */
void model_set_start_values(ModelData *md);
/* Whole-model checks before leaving Initialization Mode. */
int model_check_initial(const ModelData *md, char *msg, size_t n);

int model_get_real(const ModelData *md, unsigned vr, double *value, char *msg, size_t n);
int model_set_real(ModelData *md, unsigned vr, double value, char *msg, size_t n);
int model_get_integer(const ModelData *md, unsigned vr, int *value, char *msg, size_t n);
int model_set_integer(ModelData *md, unsigned vr, int value, char *msg, size_t n);

/* 1 if an input whose change makes the dynamics jump (fault, efficiency) differs
 * between `before` and `after`: set in Event Mode, such a change is reported to a
 * Model Exchange importer as valuesOfContinuousStatesChanged, so that an importer
 * which restarts its integrator only on that flag restarts it. thrust_cmd and
 * current_ned are continuous inputs without such a report. */
int model_dynamics_inputs_differ(const ModelData *before, const ModelData *after);

/* Model Exchange: the MODEL_NX continuous states and their derivatives. */
void model_get_states(const ModelData *md, double x[MODEL_NX]);
int model_set_states(ModelData *md, const double x[MODEL_NX], char *msg, size_t n);
int model_get_derivatives(const ModelData *md, double dx[MODEL_NX], char *msg, size_t n);

/* Co-Simulation: the internal step and one RK4 substep of h seconds starting
 * at time t (for messages). MODEL_DISCARD leaves the state unchanged. */
double model_internal_step(const ModelData *md);
int model_substep(ModelData *md, double t, double h, char *msg, size_t n);

#endif /* ODIN_VARIABLES_H */
