/* Model-agnostic core of the FMI 2.0 and 3.0 layers: the instance, its state
 * machine, logging, variable access, Model Exchange and Co-Simulation.
 *
 * fmi2.c and fmi3.c translate the FMI API onto these functions; the model is
 * reached only through variables.h. Status codes are numbered as both
 * fmi2Status and fmi3Status (OK 0, Warning 1, Discard 2, Error 3, Fatal 4).
 */
#ifndef ODIN_FMU_H
#define ODIN_FMU_H

#include <stddef.h>

#include "variables.h"

typedef enum {
    FMU_OK = 0,
    FMU_WARNING = 1,
    FMU_DISCARD = 2,
    FMU_ERROR = 3,
    FMU_FATAL = 4
} FmuStatus;

typedef enum { FMU_MODEL_EXCHANGE = 0, FMU_CO_SIMULATION = 1 } FmuKind;

/* Machine states, as bits so that a call can name the states it is legal in. */
#define ST_INSTANTIATED (1u << 0)
#define ST_INITIALIZATION (1u << 1)
#define ST_STEP (1u << 2)          /* CS: FMI 2 stepComplete, FMI 3 Step Mode */
#define ST_STEP_FAILED (1u << 3)   /* CS: a doStep returned Discard */
#define ST_EVENT (1u << 4)         /* ME: Event Mode */
#define ST_CONTINUOUS (1u << 5)    /* ME: Continuous-Time Mode */
#define ST_TERMINATED (1u << 6)
#define ST_ANY 0x7Fu

/* Debug-logging categories (bits); messages with a non-OK status are always logged. */
#define LOG_EVENTS (1u << 0)
#define LOG_STATUS_WARNING (1u << 1)
#define LOG_STATUS_DISCARD (1u << 2)
#define LOG_STATUS_ERROR (1u << 3)
#define LOG_STATUS_FATAL (1u << 4)
#define LOG_ALL 0x1Fu

typedef struct FmuInstance FmuInstance;

/* Passes one formatted message to the importer (implemented per FMI version). */
typedef void (*FmuLogAdapter)(const FmuInstance *inst, FmuStatus status, const char *category,
                              const char *message);
typedef void (*FmuGenericFunction)(void);

struct FmuInstance {
    char *name;
    int fmi_version;                    /* 2 or 3 */
    FmuKind kind;
    unsigned state;                     /* one ST_* bit */
    int logging_on;
    unsigned log_categories;            /* LOG_* bits enabled for debug messages */
    FmuLogAdapter log_adapter;
    FmuGenericFunction log_callback;    /* the importer's logger, cast by the adapter */
    void *log_env;                      /* componentEnvironment / instanceEnvironment */
    void *(*alloc)(size_t nobj, size_t size);
    void (*dealloc)(void *obj);
    double time;                        /* s */
    double start_time, stop_time;
    int stop_time_defined;
    double last_successful_time;        /* s, CS */
    int dynamics_changed;               /* ME: an input set in Event Mode made the dynamics
                                           jump; reported once by the next discrete update */
    ModelData md;
};

FmuInstance *fmu_instantiate(int fmi_version, FmuKind kind, const char *name,
                             const char *token, FmuLogAdapter adapter,
                             FmuGenericFunction callback, void *env, int logging_on,
                             void *(*alloc)(size_t, size_t), void (*dealloc)(void *));
void fmu_free(FmuInstance *inst);

void fmu_log(const FmuInstance *inst, FmuStatus status, unsigned category, const char *fmt,
             ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* FMU_OK if inst->state is in `allowed`, else logs and returns FMU_ERROR. */
FmuStatus fmu_check_state(FmuInstance *inst, const char *fn, unsigned allowed);
FmuStatus fmu_check_kind(FmuInstance *inst, const char *fn, FmuKind kind);

FmuStatus fmu_set_debug_logging(FmuInstance *inst, const char *fn, int logging_on,
                                size_t n, const char *const categories[]);
FmuStatus fmu_setup_experiment(FmuInstance *inst, const char *fn, int tolerance_defined,
                               double tolerance, double start_time, int stop_time_defined,
                               double stop_time);
FmuStatus fmu_enter_initialization_mode(FmuInstance *inst, const char *fn);
FmuStatus fmu_exit_initialization_mode(FmuInstance *inst, const char *fn);
FmuStatus fmu_terminate(FmuInstance *inst, const char *fn);
FmuStatus fmu_reset(FmuInstance *inst, const char *fn);

FmuStatus fmu_get_real(FmuInstance *inst, const char *fn, const unsigned vr[], size_t nvr,
                       double value[]);
FmuStatus fmu_set_real(FmuInstance *inst, const char *fn, const unsigned vr[], size_t nvr,
                       const double value[]);
FmuStatus fmu_get_integer(FmuInstance *inst, const char *fn, const unsigned vr[], size_t nvr,
                          int value[]);
FmuStatus fmu_set_integer(FmuInstance *inst, const char *fn, const unsigned vr[], size_t nvr,
                          const int value[]);
/* Any call on a type this model has no variables of: OK for nvr == 0, else Error. */
FmuStatus fmu_no_such_type(FmuInstance *inst, const char *fn, const unsigned vr[], size_t nvr,
                           const char *type_name);
/* A function the FMU does not provide (its capability flag is false). */
FmuStatus fmu_not_supported(FmuInstance *inst, const char *fn, const char *why);

/* Model Exchange */
FmuStatus fmu_set_time(FmuInstance *inst, const char *fn, double time);
FmuStatus fmu_set_continuous_states(FmuInstance *inst, const char *fn, const double x[],
                                    size_t nx);
FmuStatus fmu_get_continuous_states(FmuInstance *inst, const char *fn, double x[], size_t nx);
FmuStatus fmu_get_derivatives(FmuInstance *inst, const char *fn, double dx[], size_t nx);
FmuStatus fmu_get_nominals(FmuInstance *inst, const char *fn, double x[], size_t nx);
FmuStatus fmu_get_event_indicators(FmuInstance *inst, const char *fn, double z[], size_t nz);
FmuStatus fmu_enter_event_mode(FmuInstance *inst, const char *fn);
/* *values_changed: whether the importer must treat the continuous states as changed
 * (an input set in this Event Mode made the dynamics jump); reported once. */
FmuStatus fmu_update_discrete_states(FmuInstance *inst, const char *fn, int *values_changed);
FmuStatus fmu_enter_continuous_time_mode(FmuInstance *inst, const char *fn);
FmuStatus fmu_completed_integrator_step(FmuInstance *inst, const char *fn);

/* Co-Simulation: classical RK4 in n = max(1, ceil(h/internal_step (1 - 1e-9)))
 * equal substeps; the end time is tc + h. */
int fmu_substep_count(double h, double internal_step);
FmuStatus fmu_do_step(FmuInstance *inst, const char *fn, double tc, double h);

/* FMU state: a plain copy of the instance's data. Serialized, it is that copy
 * followed by its CRC-32 (the zlib/IEEE 802.3 CRC of the preceding bytes, 4 bytes
 * little-endian); a serialized state whose CRC does not match is refused. */
FmuStatus fmu_get_fmu_state(FmuInstance *inst, const char *fn, void **state);
FmuStatus fmu_set_fmu_state(FmuInstance *inst, const char *fn, const void *state);
FmuStatus fmu_free_fmu_state(FmuInstance *inst, const char *fn, void **state);
size_t fmu_serialized_state_size(void);
FmuStatus fmu_serialize_fmu_state(FmuInstance *inst, const char *fn, const void *state,
                                  unsigned char buffer[], size_t size);
FmuStatus fmu_deserialize_fmu_state(FmuInstance *inst, const char *fn,
                                    const unsigned char buffer[], size_t size, void **state);

#endif /* ODIN_FMU_H */
