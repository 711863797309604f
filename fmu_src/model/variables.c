/* The ODIN model instance: variables by value reference, validation, states,
 * derivatives and one Co-Simulation substep (see variables.h). */
#include "variables.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

/* The name of the thruster inputs: the ESC commands of a vehicle with curves (SPEC sec. 10),
 * the commanded forces (N) of one with ideal thrusters. */
#ifdef ODIN_HAS_CURVES
#define ODIN_INPUT_NAME "command"
#else
#define ODIN_INPUT_NAME "thrust_cmd"
#endif

/* Blocks of structured names, 1-based: name[1] .. name[count]. */
typedef struct {
    unsigned first;
    unsigned count;
    const char *name;
} Block;

static const Block BLOCKS[] = {
    {VR_THRUST_CMD, ODIN_N_THRUSTERS, ODIN_INPUT_NAME},
    {VR_EFFICIENCY, ODIN_N_THRUSTERS, "efficiency"},
    {VR_FAULT, ODIN_N_THRUSTERS, "fault"},
    {VR_ETA, ODIN_N_DOF, "eta"},
    {VR_NU, ODIN_N_DOF, "nu"},
    {VR_THRUST, ODIN_N_THRUSTERS, "thrust"},
    {VR_CURRENT, ODIN_N_THRUSTERS, "current"},
    {VR_ETA0, ODIN_N_DOF, "eta0"},
    {VR_NU0, ODIN_N_DOF, "nu0"},
    {VR_DER_ETA, ODIN_N_DOF, "der(eta"},
    {VR_DER_NU, ODIN_N_DOF, "der(nu"},
    {VR_THRUST_LAG, ODIN_N_THRUSTERS, "thrust_lag"},
    {VR_DER_THRUST_LAG, ODIN_N_THRUSTERS, "der(thrust_lag"},
    {VR_CURRENT_NED, ODIN_N_CURRENT_AXES, "current_ned"},
};

/* The physical parameters: entry k (VR_PARAM_FIRST + k) is ((double *)&p)[k], in the
 * blocks of config.h's ODIN_PARAMETER_BLOCKS (name[i] or name[i,j], row-major). */
typedef enum { LOWER_NONE, LOWER_POSITIVE, LOWER_NONNEGATIVE } Lower;

typedef struct {
    unsigned first;   /* value reference of the first entry */
    unsigned count;   /* entries */
    unsigned cols;    /* 0: a scalar (count 1) or a vector; else the columns of a matrix */
    const char *name;
    Lower lower;
} ParamBlock;

#define ODIN_PARAM_BLOCK_ENTRY(field, vr, count, cols, name, lower) {vr, count, cols, name, lower},
static const ParamBlock PARAMS[] = {ODIN_PARAMETER_BLOCKS(ODIN_PARAM_BLOCK_ENTRY)};
#undef ODIN_PARAM_BLOCK_ENTRY
#define N_PARAM_BLOCKS (sizeof(PARAMS) / sizeof(PARAMS[0]))

static const ParamBlock *param_block(unsigned vr) {
    for (size_t b = 0; b < N_PARAM_BLOCKS; b++) {
        if (vr >= PARAMS[b].first && vr < PARAMS[b].first + PARAMS[b].count) return &PARAMS[b];
    }
    return NULL;
}

static void param_name(unsigned vr, char *buf, size_t n) {
    const ParamBlock *b = param_block(vr);
    const unsigned k = vr - b->first;
    if (b->count == 1 && b->cols == 0) {
        snprintf(buf, n, "%s", b->name);
    } else if (b->cols == 0) {
        snprintf(buf, n, "%s[%u]", b->name, k + 1);
    } else {
        snprintf(buf, n, "%s[%u,%u]", b->name, k / b->cols + 1, k % b->cols + 1);
    }
}

static int in_block(unsigned vr, unsigned first, unsigned count) {
    return vr >= first && vr < first + count;
}

static double *param_slot(OdinParams *p, unsigned index) {
    return (double *)p + index;
}

static double param_value(const OdinParams *p, unsigned index) {
    return ((const double *)p)[index];
}

VarKind model_var_kind(unsigned vr) {
    if (vr == VR_TIME) return VAR_INDEPENDENT;
    if (in_block(vr, VR_THRUST_CMD, 2 * ODIN_N_THRUSTERS)) return VAR_INPUT_CONTINUOUS;
    if (in_block(vr, VR_FAULT, ODIN_N_THRUSTERS)) return VAR_INPUT_DISCRETE;
    if (in_block(vr, VR_ETA, VR_ETA0 - VR_ETA)) return VAR_OUTPUT;
    if (in_block(vr, VR_ETA0, VR_DER_ETA - VR_ETA0)) return VAR_PARAMETER;
    if (in_block(vr, VR_DER_ETA, VR_DER_THRUST_LAG + ODIN_N_THRUSTERS - VR_DER_ETA))
        return VAR_LOCAL;
    if (in_block(vr, VR_CURRENT_NED, ODIN_N_CURRENT_AXES)) return VAR_INPUT_CONTINUOUS;
#ifdef ODIN_HAS_CURVES
    if (vr == VR_THRUST_SCALE) return VAR_PARAMETER;
#endif
    return VAR_NONE;
}

VarType model_var_type(unsigned vr) {
    if (in_block(vr, VR_FAULT, ODIN_N_THRUSTERS)) return VT_INTEGER;
    return model_var_kind(vr) == VAR_NONE ? VT_NONE : VT_REAL;
}

void model_var_name(unsigned vr, char *buf, size_t n) {
    if (n == 0) return;
    if (vr == VR_TIME) {
        snprintf(buf, n, "time");
        return;
    }
    for (size_t b = 0; b < sizeof(BLOCKS) / sizeof(BLOCKS[0]); b++) {
        if (in_block(vr, BLOCKS[b].first, BLOCKS[b].count)) {
            const int is_der = strncmp(BLOCKS[b].name, "der(", 4) == 0;
            snprintf(buf, n, "%s[%u]%s", BLOCKS[b].name, vr - BLOCKS[b].first + 1,
                     is_der ? ")" : "");
            return;
        }
    }
    if (in_block(vr, VR_PARAM_FIRST, ODIN_N_PARAMS)) {
        param_name(vr, buf, n);
        return;
    }
    if (vr == VR_INTERNAL_STEP) {
        snprintf(buf, n, "internal_step");
        return;
    }
#ifdef ODIN_HAS_CURVES
    if (vr == VR_THRUST_SCALE) {
        snprintf(buf, n, "thrust_scale");
        return;
    }
#endif
    snprintf(buf, n, "<unknown value reference %u>", vr);
}

static void reset_state_from_start(ModelData *md) {
    for (int i = 0; i < ODIN_N_DOF; i++) {
        md->x[i] = md->eta0[i];
        md->x[ODIN_N_DOF + i] = md->nu0[i];
    }
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) md->x[2 * ODIN_N_DOF + i] = 0.0;
}

#ifdef ODIN_HAS_CURVES
/* The thrust command[i] settles to and the table's current at it, kept beside it
 * (OdinInputs.target, OdinInputs.table_current). */
static void refresh_target(ModelData *md, int i) {
    md->target[i] = odin_curve_target(md->thrust_scale, i, md->thrust_cmd[i]);
    md->table_current[i] = odin_curve_current(i, md->thrust_cmd[i]);
}
#endif

void model_set_start_values(ModelData *md) {
    memset(md, 0, sizeof(*md));
    odin_default_params(&md->p);
    (void)odin_derive(&md->p, &md->d);
    md->internal_step = DEFAULT_INTERNAL_STEP;
#ifdef ODIN_HAS_CURVES
    static const double neutral[ODIN_N_THRUSTERS] = ODIN_CURVE_NEUTRAL;
#endif
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
#ifdef ODIN_HAS_CURVES
        md->thrust_cmd[i] = neutral[i]; /* command[i] starts at its curve's neutral */
#else
        md->thrust_cmd[i] = DEFAULT_THRUST_CMD;
#endif
        md->efficiency[i] = DEFAULT_EFFICIENCY;
        md->fault[i] = DEFAULT_FAULT;
    }
    for (int k = 0; k < ODIN_N_CURRENT_AXES; k++) md->current_ned[k] = DEFAULT_CURRENT_NED;
#ifdef ODIN_HAS_CURVES
    md->thrust_scale = DEFAULT_THRUST_SCALE;
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) refresh_target(md, i);
#endif
    reset_state_from_start(md);
}

int model_check_initial(const ModelData *md, char *msg, size_t n) {
    if (!md->d.valid) {
        snprintf(msg, n, "the mass matrix M = M_RB + M_A is not symmetric positive definite for "
                         "these parameters (check m, r_G, I_O and M_A)");
        return MODEL_ERROR;
    }
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
        const double limit = fmin(md->p.max_forward[i], md->p.max_reverse[i]);
        if (!(md->p.deadband[i] < limit)) {
            snprintf(msg, n, "deadband[%d] = %.17g N must be below both thrust limits of "
                             "thruster %d (max_forward %.17g N, max_reverse %.17g N)",
                     i + 1, md->p.deadband[i], i + 1, md->p.max_forward[i],
                     md->p.max_reverse[i]);
            return MODEL_ERROR;
        }
    }
#ifdef ODIN_HAS_CURVES
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
        if (odin_slew(i) > 0.0 && !(md->p.tau[i] > 0.0)) {
            snprintf(msg, n, "thruster %d has a slew limit of %.17g N/s but tau[%d] = %.17g s: "
                             "the slew limit bounds the rate of the thrust lag, so it needs "
                             "tau > 0",
                     i + 1, odin_slew(i), i + 1, md->p.tau[i]);
            return MODEL_ERROR;
        }
    }
#endif
    if (!odin_pitch_ok(md->x[4])) {
        snprintf(msg, n, "initial pitch eta0[5] = %.6g rad reaches the Euler singularity "
                         "(|theta| must stay below %.1f deg)", md->x[4], ODIN_PITCH_LIMIT_DEG);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

int model_dynamics_inputs_differ(const ModelData *before, const ModelData *after) {
    for (int i = 0; i < ODIN_N_THRUSTERS; i++) {
        if (before->fault[i] != after->fault[i] || before->efficiency[i] != after->efficiency[i])
            return 1;
    }
    return 0;
}

static OdinInputs inputs_of(const ModelData *md) {
    OdinInputs in;
    in.thrust_cmd = md->thrust_cmd;
    in.fault = md->fault;
    in.efficiency = md->efficiency;
    in.current_ned = md->current_ned;
#ifdef ODIN_HAS_CURVES
    in.target = md->target;
    in.table_current = md->table_current;
#endif
    return in;
}

static int derivative_error(const ModelData *md, int status, char *msg, size_t n) {
    if (status == ODIN_PITCH_LIMIT) {
        snprintf(msg, n, "pitch theta = %.9g rad (%.4f deg) reaches the Euler singularity "
                         "(|theta| must stay below %.1f deg)",
                 md->x[4], md->x[4] * 180.0 / 3.141592653589793, ODIN_PITCH_LIMIT_DEG);
    } else if (status == ODIN_SINGULAR_MASS) {
        snprintf(msg, n, "the mass matrix is not positive definite for these parameters");
    } else {
        snprintf(msg, n, "the state derivatives are not finite at this state");
    }
    return MODEL_ERROR;
}

int model_get_derivatives(const ModelData *md, double dx[MODEL_NX], char *msg, size_t n) {
    if (!md->d.valid) return derivative_error(md, ODIN_SINGULAR_MASS, msg, n);
    const OdinInputs in = inputs_of(md);
    double tmp[MODEL_NX];
    const int status = odin_derivatives(&md->p, &md->d, &in, md->x, tmp);
    if (status != ODIN_OK) return derivative_error(md, status, msg, n);
    memcpy(dx, tmp, sizeof(tmp));
    return MODEL_OK;
}

int model_get_real(const ModelData *md, unsigned vr, double *value, char *msg, size_t n) {
    if (in_block(vr, VR_THRUST_CMD, ODIN_N_THRUSTERS)) {
        *value = md->thrust_cmd[vr - VR_THRUST_CMD];
    } else if (in_block(vr, VR_EFFICIENCY, ODIN_N_THRUSTERS)) {
        *value = md->efficiency[vr - VR_EFFICIENCY];
    } else if (in_block(vr, VR_CURRENT_NED, ODIN_N_CURRENT_AXES)) {
        *value = md->current_ned[vr - VR_CURRENT_NED];
    } else if (in_block(vr, VR_ETA, 2 * ODIN_N_DOF)) {
        *value = md->x[vr - VR_ETA];
    } else if (in_block(vr, VR_THRUST, ODIN_N_THRUSTERS)) {
        const int i = (int)(vr - VR_THRUST);
        const OdinInputs in = inputs_of(md);
        *value = odin_thruster_force(odin_effort_of(&md->p, &in, md->x, i), md->fault[i],
                                     md->efficiency[i]);
    } else if (in_block(vr, VR_CURRENT, ODIN_N_THRUSTERS)) {
        const int i = (int)(vr - VR_CURRENT);
        const OdinInputs in = inputs_of(md);
        *value = odin_thruster_current(&md->p, &in, i, odin_effort_of(&md->p, &in, md->x, i));
    } else if (in_block(vr, VR_ETA0, ODIN_N_DOF)) {
        *value = md->eta0[vr - VR_ETA0];
    } else if (in_block(vr, VR_NU0, ODIN_N_DOF)) {
        *value = md->nu0[vr - VR_NU0];
    } else if (in_block(vr, VR_PARAM_FIRST, ODIN_N_PARAMS)) {
        *value = param_value(&md->p, vr - VR_PARAM_FIRST);
    } else if (vr == VR_INTERNAL_STEP) {
        *value = md->internal_step;
#ifdef ODIN_HAS_CURVES
    } else if (vr == VR_THRUST_SCALE) {
        *value = md->thrust_scale;
#endif
    } else if (in_block(vr, VR_DER_ETA, 2 * ODIN_N_DOF)) {
        double dx[MODEL_NX];
        if (model_get_derivatives(md, dx, msg, n) != MODEL_OK) return MODEL_ERROR;
        *value = dx[vr - VR_DER_ETA];
    } else if (in_block(vr, VR_THRUST_LAG, ODIN_N_THRUSTERS)) {
        *value = md->x[2 * ODIN_N_DOF + vr - VR_THRUST_LAG];
    } else if (in_block(vr, VR_DER_THRUST_LAG, ODIN_N_THRUSTERS)) {
        double dx[MODEL_NX];
        if (model_get_derivatives(md, dx, msg, n) != MODEL_OK) return MODEL_ERROR;
        *value = dx[2 * ODIN_N_DOF + vr - VR_DER_THRUST_LAG];
    } else {
        snprintf(msg, n, "value reference %u is not a Real variable of this model", vr);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

static int set_parameter(ModelData *md, unsigned index, double value, char *msg, size_t n) {
    const unsigned vr = VR_PARAM_FIRST + index;
    const ParamBlock *info = param_block(vr);
    char name[48];
    if ((info->lower == LOWER_POSITIVE && !(value > 0.0)) ||
        (info->lower == LOWER_NONNEGATIVE && !(value >= 0.0))) {
        param_name(vr, name, sizeof(name));
        snprintf(msg, n, "parameter %s must be %s 0, got %.17g", name,
                 info->lower == LOWER_POSITIVE ? ">" : ">=", value);
        return MODEL_ERROR;
    }
    *param_slot(&md->p, index) = value;
    /* Re-derive M^-1 and E now; a singular M is reported when leaving
     * Initialization Mode, so that parameters may be set in any order. */
    (void)odin_derive(&md->p, &md->d);
    return MODEL_OK;
}

int model_set_real(ModelData *md, unsigned vr, double value, char *msg, size_t n) {
    char name[48]; /* formatted only for a message: this runs for every value set */
    if (model_var_type(vr) != VT_REAL || model_var_kind(vr) == VAR_INDEPENDENT) {
        snprintf(msg, n, "value reference %u is not a Real variable that can be set", vr);
        return MODEL_ERROR;
    }
    if (!isfinite(value)) {
        model_var_name(vr, name, sizeof(name));
        snprintf(msg, n, "%s must be finite, got %g", name, value);
        return MODEL_ERROR;
    }
    if (in_block(vr, VR_THRUST_CMD, ODIN_N_THRUSTERS)) {
        md->thrust_cmd[vr - VR_THRUST_CMD] = value;
#ifdef ODIN_HAS_CURVES
        refresh_target(md, (int)(vr - VR_THRUST_CMD));
#endif
    } else if (in_block(vr, VR_EFFICIENCY, ODIN_N_THRUSTERS)) {
        if (value < 0.0 || value > 1.0) {
            model_var_name(vr, name, sizeof(name));
            snprintf(msg, n, "%s must lie in [0, 1], got %.17g", name, value);
            return MODEL_ERROR;
        }
        md->efficiency[vr - VR_EFFICIENCY] = value;
    } else if (in_block(vr, VR_CURRENT_NED, ODIN_N_CURRENT_AXES)) {
        md->current_ned[vr - VR_CURRENT_NED] = value;
    } else if (in_block(vr, VR_ETA0, ODIN_N_DOF)) {
        if (vr == VR_ETA0 + 4 && !odin_pitch_ok(value)) {
            model_var_name(vr, name, sizeof(name));
            snprintf(msg, n, "%s = %.9g rad reaches the Euler singularity "
                             "(|theta| must stay below %.1f deg)",
                     name, value, ODIN_PITCH_LIMIT_DEG);
            return MODEL_ERROR;
        }
        md->eta0[vr - VR_ETA0] = value;
        reset_state_from_start(md);
    } else if (in_block(vr, VR_NU0, ODIN_N_DOF)) {
        md->nu0[vr - VR_NU0] = value;
        reset_state_from_start(md);
    } else if (in_block(vr, VR_PARAM_FIRST, ODIN_N_PARAMS)) {
        return set_parameter(md, vr - VR_PARAM_FIRST, value, msg, n);
    } else if (vr == VR_INTERNAL_STEP) {
        if (!(value > 0.0)) {
            snprintf(msg, n, "internal_step must be > 0 s, got %.17g", value);
            return MODEL_ERROR;
        }
        md->internal_step = value;
#ifdef ODIN_HAS_CURVES
    } else if (vr == VR_THRUST_SCALE) {
        if (!(value > 0.0)) {
            snprintf(msg, n, "thrust_scale must be > 0, got %.17g", value);
            return MODEL_ERROR;
        }
        md->thrust_scale = value;
        for (int i = 0; i < ODIN_N_THRUSTERS; i++) refresh_target(md, i);
#endif
    } else {
        model_var_name(vr, name, sizeof(name));
        snprintf(msg, n, "%s (value reference %u) cannot be set: it is computed by the model",
                 name, vr);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

int model_get_integer(const ModelData *md, unsigned vr, int *value, char *msg, size_t n) {
    if (!in_block(vr, VR_FAULT, ODIN_N_THRUSTERS)) {
        snprintf(msg, n, "value reference %u is not an Integer variable of this model", vr);
        return MODEL_ERROR;
    }
    *value = md->fault[vr - VR_FAULT];
    return MODEL_OK;
}

int model_set_integer(ModelData *md, unsigned vr, int value, char *msg, size_t n) {
    if (!in_block(vr, VR_FAULT, ODIN_N_THRUSTERS)) {
        snprintf(msg, n, "value reference %u is not an Integer variable of this model", vr);
        return MODEL_ERROR;
    }
    if (value < ODIN_FAULT_HEALTHY || value > ODIN_FAULT_JAMMED) {
        snprintf(msg, n, "fault[%u] must be 0 (healthy), 1 (lost propeller) or 2 (jammed), "
                         "got %d", vr - VR_FAULT + 1, value);
        return MODEL_ERROR;
    }
    md->fault[vr - VR_FAULT] = value;
    return MODEL_OK;
}

void model_get_states(const ModelData *md, double x[MODEL_NX]) {
    memcpy(x, md->x, sizeof(md->x));
}

int model_set_states(ModelData *md, const double x[MODEL_NX], char *msg, size_t n) {
    for (int i = 0; i < MODEL_NX; i++) {
        if (!isfinite(x[i])) {
            char name[48];
            model_var_name(i < 12 ? VR_ETA + (unsigned)i : VR_THRUST_LAG + (unsigned)(i - 12),
                           name, sizeof(name));
            snprintf(msg, n, "continuous state %d (%s) must be finite, got %g", i + 1, name,
                     x[i]);
            return MODEL_ERROR;
        }
    }
    memcpy(md->x, x, sizeof(md->x));
    return MODEL_OK;
}

double model_internal_step(const ModelData *md) {
    return md->internal_step;
}

int model_substep(ModelData *md, double t, double h, char *msg, size_t n) {
    if (!md->d.valid) return derivative_error(md, ODIN_SINGULAR_MASS, msg, n);
    const OdinInputs in = inputs_of(md);
    double bad_theta = 0.0;
    const int status = odin_rk4_substep(&md->p, &md->d, &in, md->x, h, &bad_theta);
    if (status == ODIN_OK) return MODEL_OK;
    if (status == ODIN_PITCH_LIMIT) {
        snprintf(msg, n, "pitch theta = %.9g rad (%.4f deg) reaches the Euler singularity "
                         "(|theta| must stay below %.1f deg) in the RK4 substep from "
                         "t = %.17g s to t = %.17g s",
                 bad_theta, bad_theta * 180.0 / 3.141592653589793, ODIN_PITCH_LIMIT_DEG, t,
                 t + h);
    } else {
        snprintf(msg, n, "the state becomes non-finite in the RK4 substep from t = %.17g s "
                         "to t = %.17g s", t, t + h);
    }
    return MODEL_DISCARD;
}
