/* brc_fmi.h -- what the FMI 2 and FMI 3 functions of a blockrc FMU have in common.
 *
 * fmi2_functions.c and fmi3_functions.c are thin: they unpack their version's
 * arguments, call these functions and translate the result. Status codes are the
 * standard's numbers, equal in FMI 2 and FMI 3 (OK 0, Warning 1, Discard 2, Error 3).
 *
 * Everything declared here is static: the FMU is one translation unit (fmu.c).
 */
#ifndef BRC_FMI_H
#define BRC_FMI_H

#include <stddef.h>
#include "brc_engine.h"

#define BRC_OK 0
#define BRC_WARNING 1
#define BRC_DISCARD 2
#define BRC_ERROR 3

struct BrcInstance;
/* Hands one formatted message to the importer's logger (the version's signature). */
typedef void (*brc_emit_fn)(const struct BrcInstance *c, int status, const char *category, const char *text);

/* The version-independent part of an FMI instance; each version's instance starts with it. */
typedef struct BrcInstance {
    BrcEngine *e;
    char name[128];
    int cosim;                 /* instantiated for co-simulation */
    int log_events;            /* category logEvents enabled (debug logging on) */
    brc_emit_fn emit;          /* NULL: no logger */
} BrcInstance;

/* Errors and warnings always reach the logger; events (status OK) only with debug logging on. */
static void brc_log(const BrcInstance *c, int status, const char *category, const char *fmt, ...);
/* A refused call (the message of the engine or of the variable access). */
static int brc_report_failure(BrcInstance *c, const char *function);
/* A failure of the run itself: the instance can only be reset, restored or freed. */
static int brc_engine_error(BrcInstance *c, const char *function);
static int brc_refuse(BrcInstance *c, const char *function, const char *what);

/* Checks the instantiation token (called `token_word` in messages: "GUID" in FMI 2) and the
   interface; 0 if the model fits, else -1 with the reason in why[0..n_why). */
static int brc_can_instantiate(int cosim, const char *token, const char *token_word, const char *function,
                               char *why, size_t n_why);
/* Fills `c` (already allocated, zeroed) with a new engine; -1 if out of memory. */
static int brc_init_instance(BrcInstance *c, const char *name, int cosim, int logging_on, brc_emit_fn emit);
static void brc_free_instance(BrcInstance *c);

static int brc_set_debug_logging(BrcInstance *c, int logging_on, size_t n, const char *const categories[],
                                 const char *function);
/* The experiment: start time, tolerance (overrides the solver's rtol; atol = tolerance / 100);
   the stop time is not needed. */
static int brc_setup(BrcInstance *c, int tolerance_defined, double tolerance, double start_time,
                     int stop_time_defined, double stop_time);
static int brc_enter_initialization(BrcInstance *c);
static int brc_exit_initialization(BrcInstance *c, const char *function);

static int brc_get_values(BrcInstance *c, const unsigned int *vr, size_t nvr, double *values, size_t n,
                          const char *function);
static int brc_set_values(BrcInstance *c, const unsigned int *vr, size_t nvr, const double *values, size_t n,
                          const char *function);
static int brc_no_variables(BrcInstance *c, size_t nvr, const char *function);

/* FMU state (an engine copy). */
static int brc_get_state(BrcInstance *c, void **state, const char *function);
static int brc_set_state(BrcInstance *c, const void *state, const char *function);
static void brc_free_state(void **state);
static size_t brc_state_bytes(const void *state);
static int brc_serialize_state(BrcInstance *c, const void *state, unsigned char *bytes, size_t size,
                               const char *function);
static int brc_deserialize_state(BrcInstance *c, const unsigned char *bytes, size_t size, void **state,
                                 const char *function);

/* Model exchange. */
static int brc_update_discrete_states(BrcInstance *c, BrcEventInfo *info, const char *function);
static int brc_completed_integrator_step(BrcInstance *c, int *enter_event_mode, int *terminate,
                                         const char *function);
static int brc_check_states(BrcInstance *c, size_t nx, const char *function);
static int brc_set_continuous_states(BrcInstance *c, const double *x, size_t nx, const char *function);
static int brc_get_continuous_states(BrcInstance *c, double *x, size_t nx, const char *function);
static int brc_get_derivatives(BrcInstance *c, double *dx, size_t nx, const char *function);
static int brc_get_nominals(BrcInstance *c, double *nominals, size_t nx, const char *function);
static int brc_get_event_indicators(BrcInstance *c, double *z, size_t n, const char *function);

/* Co-simulation: one step from the FMU's time (a warning if the importer's differs). */
static int brc_do_step(BrcInstance *c, double current, double step, const char *function);
/* Output derivatives of order 1 of the outputs vr[0..nvr) (order[i] must be 1) into values[0..n). */
static int brc_output_derivatives(BrcInstance *c, const unsigned int *vr, size_t nvr, const int *order,
                                  double *values, size_t n, const char *function);

#endif
