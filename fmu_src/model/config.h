/* ODIN plant FMU: identifiers, value references, sizes and default parameters.
 *
 * This header is the one C definition of the FMU's interface. The same facts
 * are kept in co_sim/fmu_variables.py (Python) and in the two hand-kept
 * modelDescription.xml files; tests/test_fmu_build.py checks all four agree.
 *
 * Value references are unique across all types and identical in FMI 2.0 and
 * FMI 3.0 (FMI 3.0 adds the independent variable `time` at 0).
 */
#ifndef ODIN_CONFIG_H
#define ODIN_CONFIG_H

#define MODEL_IDENTIFIER odin
#define MODEL_IDENTIFIER_STRING "odin"
#define INSTANTIATION_TOKEN "{04b272b9-28bb-4aae-b2b9-f133cdaeffb3}"

/* Sizes */
#define ODIN_N_DOF 6
#define ODIN_N_THRUSTERS 8
#define ODIN_N_PARAMS 17           /* the fields of OdinParameters */
#define ODIN_NX 20                 /* ME states: eta (6), nu (6), thrust_lag (8) */
#define ODIN_NX_NO_LAG 12          /* states integrated when thrust_tau == 0 */
#define ODIN_NZ 0                  /* event indicators */

/* Pitch margin of the Euler kinematics: states with
 * cos(theta) <= cos(ODIN_PITCH_LIMIT_RAD) are refused.
 * Equals ftc_component.parameters.PITCH_LIMIT_RAD = math.radians(89.5),
 * computed the same way (degrees times pi/180). */
#define ODIN_PITCH_LIMIT_DEG 89.5
#define ODIN_PITCH_LIMIT_RAD (ODIN_PITCH_LIMIT_DEG * (3.141592653589793 / 180.0))

/* Fault modes of fault[i] */
#define ODIN_FAULT_HEALTHY 0
#define ODIN_FAULT_LOST_PROPELLER 1
#define ODIN_FAULT_JAMMED 2

/* Value references: first VR of each block of 1-based structured names,
 * e.g. thrust_cmd[i] has VR_THRUST_CMD + i - 1. */
#define VR_TIME 0                  /* FMI 3.0 only: the independent variable */
#define VR_THRUST_CMD 1            /* thrust_cmd[1..8]  input     Real    N     */
#define VR_EFFICIENCY 9            /* efficiency[1..8]  input     Real    1     */
#define VR_FAULT 17                /* fault[1..8]       input     Integer (FMI3 Int32) */
#define VR_ETA 25                  /* eta[1..6]         output    Real    m, rad (state) */
#define VR_NU 31                   /* nu[1..6]          output    Real    m/s, rad/s (state) */
#define VR_THRUST 37               /* thrust[1..8]      output    Real    N     */
#define VR_CURRENT 45              /* current[1..8]     output    Real    A     */
#define VR_ETA0 53                 /* eta0[1..6]        parameter Real    */
#define VR_NU0 59                  /* nu0[1..6]         parameter Real    */
#define VR_PARAM_FIRST 65          /* the 17 physical parameters, in this order: */
#define VR_R 65
#define VR_M 66
#define VR_ZG 67
#define VR_RHO 68
#define VR_RHO_V 69
#define VR_G 70
#define VR_DT1 71
#define VR_DT2 72
#define VR_D1 73
#define VR_D2 74
#define VR_R_V 75                  /* "R": lever arm of the vertical thrusters */
#define VR_RZ 76
#define VR_THRUST_MAX 77
#define VR_THRUST_TAU 78
#define VR_I_IDLE 79
#define VR_K_I 80
#define VR_I_STALL 81
#define VR_INTERNAL_STEP 82        /* parameter Real s: CS internal RK4 step */
#define VR_DER_ETA 83              /* der(eta[1..6])    local */
#define VR_DER_NU 89               /* der(nu[1..6])     local */
#define VR_THRUST_LAG 95           /* thrust_lag[1..8]  local (state) N */
#define VR_DER_THRUST_LAG 103      /* der(thrust_lag[1..8]) local */
#define VR_COUNT 111               /* VRs 0 .. VR_COUNT-1 are used */

/* Default values (SPEC sec. 2; identical to OdinParameters()) */
#define DEFAULT_R 0.31
#define DEFAULT_M 125.0
#define DEFAULT_ZG 0.05
#define DEFAULT_RHO 1000.0
#define DEFAULT_RHO_V 965.0
#define DEFAULT_G 9.81
#define DEFAULT_DT1 148.0
#define DEFAULT_DT2 100.0
#define DEFAULT_D1 280.0
#define DEFAULT_D2 230.0
#define DEFAULT_R_V 0.381
#define DEFAULT_RZ 0.508
#define DEFAULT_THRUST_MAX 40.0
#define DEFAULT_THRUST_TAU 0.0
#define DEFAULT_I_IDLE 0.2
#define DEFAULT_K_I 0.1
#define DEFAULT_I_STALL 8.0
#define DEFAULT_INTERNAL_STEP 1e-3
#define DEFAULT_EFFICIENCY 1.0
#define DEFAULT_THRUST_CMD 0.0
#define DEFAULT_FAULT 0

#endif /* ODIN_CONFIG_H */
